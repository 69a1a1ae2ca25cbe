//! `junit.xml`: a run's pass criteria as JUnit test cases, so a CI system
//! lists each criterion and shows what failed.
//!
//! One `<testsuite>` per controller flown, named `<scenario>.<controller>`,
//! with one `<testcase>` per criterion (`classname` the suite's name, `name`
//! the criterion's, e.g. `pass[1].altitude_band_m`). A failed criterion has a
//! `<failure>` whose message is the measured value against the bound; a passed
//! one carries the same text as `<system-out>`. The suite's own `<system-out>` holds
//! every STATUSTEXT the vehicle sent, with its simulated time and severity. This is the common subset of
//! the format that Jenkins, GitLab and the GitHub Actions reporters read.
//! Written by hand: the document is a dozen element kinds deep and the only
//! subtlety is escaping.

use std::fmt::Write as _;

use crate::summary::Summary;

/// Escapes text for an XML attribute value or element content. Characters
/// XML 1.0 cannot carry at all (C0 controls other than tab, newline and
/// carriage return) become U+FFFD, so any detail text gives a well-formed file.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Newlines and tabs in attributes would be normalised to spaces by a reader; keep them.
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// The JUnit XML document of `summary`.
pub fn junit_xml(summary: &Summary) -> String {
    let tests: usize = summary.controllers.values().map(|c| c.criteria.len()).sum();
    let failures: usize = summary.controllers.values().map(|c| c.criteria.iter().filter(|c| !c.passed).count()).sum();
    let time: f64 = summary.controllers.values().map(|c| c.setup_s + c.wall_s).sum();
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<testsuites name=\"{}\" tests=\"{tests}\" failures=\"{failures}\" errors=\"0\" time=\"{time:.3}\">",
        escape(&summary.scenario)
    );
    for (controller, c) in &summary.controllers {
        let suite = escape(&format!("{}.{controller}", summary.scenario));
        let failed = c.criteria.iter().filter(|c| !c.passed).count();
        let _ = writeln!(
            out,
            "  <testsuite name=\"{suite}\" tests=\"{}\" failures=\"{failed}\" errors=\"0\" skipped=\"0\" time=\"{:.3}\">",
            c.criteria.len(),
            c.setup_s + c.wall_s
        );
        if !c.statustext.notices.is_empty() {
            // What the vehicle said, as a ground station would have shown it.
            out.push_str("    <system-out>");
            for n in &c.statustext.notices {
                out.push_str(&escape(&format!("[{:9.2} s] {} {}\n", n.time_s, n.severity, n.text)));
            }
            if c.statustext.dropped > 0 {
                out.push_str(&escape(&format!("... and {} more\n", c.statustext.dropped)));
            }
            out.push_str("</system-out>\n");
        }
        for cr in &c.criteria {
            let _ = writeln!(out, "    <testcase classname=\"{suite}\" name=\"{}\">", escape(&cr.name));
            let detail = escape(&cr.detail);
            if cr.passed {
                let _ = writeln!(out, "      <system-out>{detail}</system-out>");
            } else {
                let _ = writeln!(out, "      <failure message=\"{detail}\" type=\"criterion\">{detail}</failure>");
            }
            out.push_str("    </testcase>\n");
        }
        out.push_str("  </testsuite>\n");
    }
    out.push_str("</testsuites>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_markup_quotes_and_controls() {
        assert_eq!(escape("a < b && c > \"d\" 'e'"), "a &lt; b &amp;&amp; c &gt; &quot;d&quot; &apos;e&apos;");
        assert_eq!(escape("x\u{1}y\nz"), "x\u{FFFD}y&#10;z");
        assert_eq!(escape("|dV| 0.9 <= 2 m/s, ξ = 1"), "|dV| 0.9 &lt;= 2 m/s, ξ = 1");
    }
}
