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

    /// Appends one frame stamped with the current wall-clock time.
    pub fn record(&mut self, frame: &[u8]) -> std::io::Result<()> {
        let now_us = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(0);
        self.out.write_all(&now_us.to_be_bytes())?;
        self.out.write_all(frame)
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
