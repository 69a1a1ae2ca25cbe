//! The documentation's generated parts against the code: the parameter table in
//! `docs/commands-and-parameters.md` against `morphsim params --markdown`, and the
//! tables of `docs/results.md` against a fresh run of `scripts/results.py --check`, and
//! the links between README.md and docs/ against the files and headings they name,
//! and the README's speed table against docs/bench.md.
//!
//! The plant's tables and the morph's (the takeoff roll and the energy per km against
//! xi, three short flights) are always checked. A representative subset of the scenarios is flown (one per kind: the paper's
//! controllers and open loop, the LPV check, gusts that fail, a fault, a mission),
//! so the check stays within a few seconds of a release build; `MORPHSIM_RESULTS_ALL=1`
//! flies every documented scenario. Timing is never compared.

use std::path::Path;
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The scenarios the default check flies.
const SUBSET: [&str; 5] = [
    "paper/controller-check",
    "paper/model-check",
    "robust/paper-point-gust-moderate",
    "faults/throttle-loss",
    "examples/rectangle-morph",
];

fn between<'a>(text: &'a str, name: &str) -> &'a str {
    let begin = format!("<!-- begin {name} -->\n");
    let end = format!("<!-- end {name} -->");
    let start = text.find(&begin).unwrap_or_else(|| panic!("no `{begin}` marker")) + begin.len();
    let stop = text[start..].find(&end).unwrap_or_else(|| panic!("no `{end}` marker")) + start;
    &text[start..stop]
}

#[test]
fn parameter_table_is_generated_from_the_definitions() {
    let out = Command::new(env!("CARGO_BIN_EXE_morphsim")).args(["params", "--markdown"]).output().expect("morphsim runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let generated = String::from_utf8(out.stdout).expect("UTF-8");
    let doc = std::fs::read_to_string(Path::new(ROOT).join("docs/commands-and-parameters.md")).expect("the doc exists");
    assert_eq!(
        between(&doc, "params"),
        generated,
        "docs/commands-and-parameters.md's parameter table is stale: paste `cargo run --release -- params --markdown` between its markers"
    );
}

#[test]
fn results_tables_match_a_fresh_run() {
    let mut cmd = Command::new("python3");
    cmd.current_dir(ROOT).arg("scripts/results.py").arg("--bin").arg(env!("CARGO_BIN_EXE_morphsim")).arg("--check");
    if std::env::var_os("MORPHSIM_RESULTS_ALL").is_none() {
        cmd.arg("--only").args(SUBSET);
    }
    let out = cmd.output().expect("python3 runs (tests/run-all.sh needs it too)");
    assert!(out.status.success(), "{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}

/// docs/hardening.md lists every attack with the figure `scripts/attacks.py` measured.
#[test]
fn hardening_lists_every_attack_with_its_figure() {
    let out = Command::new("python3").current_dir(ROOT).args(["scripts/attacks.py", "--check"]).output().expect("python3 runs");
    assert!(out.status.success(), "{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}

/// The README's speed table is docs/bench.md's numbers: every value and ratio in it
/// appears in bench.md (`scripts/bench.py` writes both from one run).
#[test]
fn readme_speed_table_is_bench_md_s() {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).expect("the README exists");
    let bench = std::fs::read_to_string(Path::new(ROOT).join("docs/bench.md")).expect("docs/bench.md exists");
    let block = between(&readme, "bench/headline");
    let rows: Vec<&str> = block.lines().skip(2).collect();
    assert!(rows.len() >= 4, "{block}");
    for row in rows {
        for cell in row.split('|').map(str::trim).skip(2).filter(|c| !c.is_empty()) {
            let value = cell.rsplit(": ").next().unwrap_or(cell).trim_end_matches(" flights/s");
            assert!(bench.contains(value), "README's `{value}` ({row}) is not in docs/bench.md: rerun `bash scripts/bench.sh`");
        }
    }
}

/// GitHub's anchor of a heading: lower case, spaces to dashes, punctuation dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

#[test]
fn links_between_the_docs_resolve() {
    let root = Path::new(ROOT);
    let mut files = vec![root.join("README.md")];
    for entry in std::fs::read_dir(root.join("docs")).expect("docs/ exists") {
        let path = entry.expect("readable").path();
        if path.extension().is_some_and(|e| e == "md") {
            files.push(path);
        }
    }
    let mut broken = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).expect("readable");
        for (i, _) in text.match_indices("](") {
            let rest = &text[i + 2..];
            let Some(end) = rest.find(')') else { continue };
            let link = &rest[..end];
            if link.starts_with("http") || link.contains(' ') {
                continue;
            }
            let (path, frag) = link.split_once('#').unwrap_or((link, ""));
            let target = if path.is_empty() { file.clone() } else { file.parent().expect("in a folder").join(path) };
            if !target.exists() {
                broken.push(format!("{}: {link} (no such file)", file.display()));
                continue;
            }
            if !frag.is_empty() && target.extension().is_some_and(|e| e == "md") {
                let doc = std::fs::read_to_string(&target).expect("readable");
                let found = doc
                    .lines()
                    .filter_map(|l| l.trim_start_matches('#').strip_prefix(' ').filter(|_| l.starts_with('#')))
                    .any(|h| anchor(h) == frag);
                if !found {
                    broken.push(format!("{}: {link} (no such heading)", file.display()));
                }
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}
