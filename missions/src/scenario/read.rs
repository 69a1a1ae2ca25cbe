//! Reading a scenario file with bounds on its size and its messages.

use super::*;

/// Largest scenario or mission file read, bytes: a thousand-item mission takes a
/// few hundred kB; parsing is not what a file of megabytes may cost.
pub const MAX_FILE_BYTES: usize = 1 << 20;

/// Longest scenario `name`, characters (it names files and junit cases).
pub const MAX_NAME_CHARS: usize = 128;

/// Reads `path` when it is at most [`MAX_FILE_BYTES`] long, checked before reading.
pub fn read_bounded(path: &Path) -> std::io::Result<String> {
    use std::io::Read as _;
    let file = std::fs::File::open(path)?;
    let limit = MAX_FILE_BYTES as u64;
    let mut text = String::new();
    // One byte past the limit shows a longer file (or one that grew) without reading it all.
    file.take(limit + 1).read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, too_long(text.len() as u64)));
    }
    Ok(text)
}

pub(super) fn too_long(len: u64) -> String {
    format!("longer than {MAX_FILE_BYTES} bytes ({len} read)")
}

/// A parser's message with every line cut to a short excerpt: TOML quotes the line
/// it failed on, which may be megabytes long.
pub(super) fn short_lines(message: &str) -> String {
    message.lines().map(|l| crate::excerpt(l).into_owned()).collect::<Vec<_>>().join("\n")
}
