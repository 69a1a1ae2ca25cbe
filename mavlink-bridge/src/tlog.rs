//! Telemetry log in MAVProxy's `.tlog` format: each frame preceded by its wall-clock
//! time as a big-endian u64 of microseconds since the Unix epoch. pymavlink's
//! `mavutil.mavlink_connection("x.tlog")` reads it back.
//!
//! A process killed without warning leaves what was flushed (every second, by the
//! server), which may end in the middle of a record: readers stop at the last whole
//! frame. A clean stop [`Tlog::close`]s it: flushed and synced to disk.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// The timestamp before each frame, bytes.
const STAMP_LEN: usize = 8;
/// The longest record: timestamp and a signed MAVLink 2 frame (280 bytes).
const RECORD_MAX: usize = STAMP_LEN + 280;

/// An open tlog. Buffered; [`Tlog::flush`] is called periodically and on shutdown.
#[derive(Debug)]
pub struct Tlog {
    out: BufWriter<File>,
}

impl Tlog {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Ok(Tlog { out: BufWriter::new(File::create(path)?) })
    }

    /// Appends one frame stamped with the current wall-clock time, as one write: a
    /// disk that fills and frees never leaves a timestamp without its frame.
    pub fn record(&mut self, frame: &[u8]) -> std::io::Result<()> {
        let now_us = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(0);
        let mut record = [0u8; RECORD_MAX];
        let len = STAMP_LEN + frame.len();
        let Some(out) = record.get_mut(..len) else {
            return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "frame longer than a MAVLink 2 frame"));
        };
        out[..STAMP_LEN].copy_from_slice(&now_us.to_be_bytes());
        out[STAMP_LEN..].copy_from_slice(frame);
        self.out.write_all(out)
    }

    /// Writes buffered frames to the file.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes and syncs the file to disk, then closes it.
    pub fn close(mut self) -> std::io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_all()
    }
}
