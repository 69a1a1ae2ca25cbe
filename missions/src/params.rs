//! Parameter files, as ground stations save them, so a vehicle can start with a
//! user's settings (`morphsim serve --params FILE`):
//!
//! - MAVProxy / ArduPilot `.parm`: `NAME VALUE` (or `NAME,VALUE`) per line;
//! - QGroundControl `.params`: `SYSID<TAB>COMPID<TAB>NAME<TAB>VALUE<TAB>TYPE`.
//!
//! `#` starts a comment; blank lines are skipped. This module only reads the format;
//! whether a name exists and a value is in range is the vehicle's parameter table's
//! check, which the caller runs naming the file and line.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::excerpt;

use thiserror::Error;

/// One `NAME VALUE` of a parameter file.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamEntry {
    /// 1-based line number, for messages.
    pub line: usize,
    pub name: String,
    pub value: f64,
}

/// Why a parameter file could not be read.
#[derive(Debug, Error)]
pub enum ParamFileError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}:{line}: {reason}")]
    Line { path: PathBuf, line: usize, reason: String },
}

/// Longest parameter name: MAVLink's 16-character param_id.
pub const NAME_MAX_CHARS: usize = 16;

/// Reads `path`.
pub fn read(path: &Path) -> Result<Vec<ParamEntry>, ParamFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ParamFileError::Io { path: path.to_owned(), source })?;
    parse(&text).map_err(|(line, reason)| ParamFileError::Line { path: path.to_owned(), line, reason })
}

/// Parses a parameter file's text; an error is (line, reason).
pub fn parse(text: &str) -> Result<Vec<ParamEntry>, (usize, String)> {
    let mut entries: Vec<ParamEntry> = Vec::new();
    // Name to its entry: the duplicate check stays linear in the file's length.
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let fields: Vec<&str> = if content.contains('\t') {
            content.split('\t').map(str::trim).collect()
        } else {
            content.split(|c: char| c == ',' || c.is_whitespace()).filter(|f| !f.is_empty()).collect()
        };
        let (name, value) = match fields.as_slice() {
            [name, value] => (*name, *value),
            // QGroundControl: vehicle id, component id, name, value, MAV_PARAM_TYPE.
            [sysid, compid, name, value, _type] if sysid.parse::<u8>().is_ok() && compid.parse::<u8>().is_ok() => (*name, *value),
            _ => return Err((line, format!("expected `NAME VALUE` or QGroundControl's 5 columns, got {:?}", excerpt(content)))),
        };
        if name.len() > NAME_MAX_CHARS {
            return Err((line, format!("{:?}: a parameter name has at most {NAME_MAX_CHARS} characters", excerpt(name))));
        }
        let value: f64 = value.parse().map_err(|_| (line, format!("{}: {:?} is not a number", excerpt(name), excerpt(value))))?;
        if !value.is_finite() {
            return Err((line, format!("{}: {value} is not a finite number", excerpt(name))));
        }
        if let Some(&first) = seen.get(name) {
            return Err((line, format!("{} is also set on line {}", excerpt(name), entries[first].line)));
        }
        seen.insert(name, entries.len());
        entries.push(ParamEntry { line, name: name.to_owned(), value });
    }
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mavproxy_and_qgc_formats() {
        let mavproxy = "# saved by MAVProxy\nAIRSPEED_CRUISE     42.000000\nCTRL_TYPE,3\n\nFS_LONG_ACTN 1 # RTL\n";
        let e = parse(mavproxy).unwrap();
        assert_eq!(e.len(), 3);
        assert_eq!((e[0].line, e[0].name.as_str(), e[0].value), (2, "AIRSPEED_CRUISE", 42.0));
        assert_eq!((e[1].name.as_str(), e[1].value), ("CTRL_TYPE", 3.0));
        assert_eq!((e[2].line, e[2].value), (5, 1.0));
        let qgc =
            "# Onboard parameters for Vehicle 1\n#\n# Vehicle-Id Component-Id Name Value Type\n1\t1\tAIRSPEED_CRUISE\t42\t9\n";
        let e = parse(qgc).unwrap();
        assert_eq!((e[0].line, e[0].name.as_str(), e[0].value), (4, "AIRSPEED_CRUISE", 42.0));
    }

    #[test]
    fn malformed_lines_name_the_line_and_reason() {
        let (line, reason) = parse("A 1\nB\n").unwrap_err();
        assert_eq!(line, 2);
        assert!(reason.contains("NAME VALUE"), "{reason}");
        let (line, reason) = parse("A 1\nB x\n").unwrap_err();
        assert_eq!(line, 2);
        assert!(reason.contains("B") && reason.contains("not a number"), "{reason}");
        let (_, reason) = parse("A nan\n").unwrap_err();
        assert!(reason.contains("finite"), "{reason}");
        let (line, reason) = parse("A 1\nA 2\n").unwrap_err();
        assert_eq!(line, 2);
        assert!(reason.contains("line 1"), "{reason}");
        assert!(parse("1\t1\tA\n").is_err());
    }

    #[test]
    fn a_huge_line_is_quoted_by_its_start() {
        let huge = format!("A 1\n{}\n", "X".repeat(5_000_000));
        let (line, reason) = parse(&huge).unwrap_err();
        assert_eq!(line, 2);
        assert!(reason.len() < 200 && reason.contains("XXX..."), "{} bytes", reason.len());
        let (_, reason) = parse(&format!("{} x\n", "N".repeat(100_000))).unwrap_err();
        assert!(reason.len() < 200, "{} bytes", reason.len());
        let (line, reason) = parse(&format!("A 1\n{} 1\n", "N".repeat(5_000_000))).unwrap_err();
        assert!(line == 2 && reason.len() < 200 && reason.contains("at most 16"), "{line}: {reason}");
    }

    #[test]
    fn duplicates_are_found_in_linear_time() {
        // 200k distinct names: the old pairwise check took minutes, this takes milliseconds.
        let text: String = (0..200_000).map(|i| format!("NAME_{i} 1\n")).collect();
        let started = std::time::Instant::now();
        assert_eq!(parse(&text).unwrap().len(), 200_000);
        assert!(started.elapsed() < std::time::Duration::from_secs(5), "{:?}", started.elapsed());
        let (line, reason) = parse(&format!("{text}NAME_7 2\n")).unwrap_err();
        assert_eq!(line, 200_001);
        assert!(reason.contains("line 8"), "{reason}");
    }
}
