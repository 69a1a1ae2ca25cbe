//! Where DataFlash logs live: a directory of ArduPilot's numbered files
//! (`00000001.BIN`, ...), which the vehicle writes and the log protocol
//! (LOG_REQUEST_LIST / LOG_REQUEST_DATA / LOG_ERASE) serves; log id N is file N.

use std::io;
use std::path::{Path, PathBuf};

/// A log's file name: ArduPilot's eight digits.
pub fn file_name(number: u32) -> String {
    format!("{number:08}.BIN")
}

/// The numbered logs in `dir`, oldest first: (number, path). No directory: none.
pub fn list(dir: &Path) -> io::Result<Vec<(u32, PathBuf)>> {
    let mut logs = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(logs),
        Err(e) => return Err(e),
    };
    for entry in entries {
        let path = entry?.path();
        let number = path
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix(".BIN"))
            .filter(|n| n.len() == 8)
            .and_then(|n| n.parse::<u32>().ok());
        if let Some(n) = number {
            logs.push((n, path));
        }
    }
    logs.sort();
    Ok(logs)
}
