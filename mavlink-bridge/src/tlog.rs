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
pub struct Tlog<W: Write = File> {
    out: BufWriter<W>,
}

impl Tlog {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Ok(Tlog { out: BufWriter::new(File::create(path)?) })
    }

    /// Flushes and syncs the file to disk, then closes it.
    pub fn close(mut self) -> std::io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_all()
    }
}

impl<W: Write> Tlog<W> {
    /// A tlog written to `out` (a file, or a test's failing disk).
    pub fn from_writer(out: W) -> Self {
        Tlog { out: BufWriter::new(out) }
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
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;

    /// A disk with `free` bytes left: writes at most 100 bytes at a time (partial
    /// writes, as a filling disk gives), then fails with ENOSPC until freed.
    #[derive(Clone, Default)]
    struct Disk {
        state: Arc<Mutex<(Vec<u8>, usize)>>,
    }

    impl Disk {
        fn free(&self, bytes: usize) {
            self.state.lock().unwrap().1 = bytes;
        }
        fn contents(&self) -> Vec<u8> {
            self.state.lock().unwrap().0.clone()
        }
    }

    impl Write for Disk {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let mut s = self.state.lock().unwrap();
            let n = buf.len().min(100).min(s.1);
            if n == 0 {
                return Err(std::io::Error::from_raw_os_error(28));
            }
            s.0.extend_from_slice(&buf[..n]);
            s.1 -= n;
            Ok(n)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// A MAVLink 2 frame's shape (start byte, payload length, 10-byte header and
    /// 2-byte checksum) with `fill` throughout, so that a torn record shows.
    fn frame(len: u8, fill: u8) -> Vec<u8> {
        let mut f = vec![fill; 12 + usize::from(len)];
        f[0] = 0xFD;
        f[1] = len;
        f
    }

    /// Splits a tlog into (timestamp, frame) records; panics on a torn one.
    fn records(bytes: &[u8]) -> Vec<Vec<u8>> {
        let mut out = Vec::new();
        let mut rest = bytes;
        while !rest.is_empty() {
            assert!(rest.len() > STAMP_LEN + 1, "{} bytes left: a timestamp without its frame", rest.len());
            let f = &rest[STAMP_LEN..];
            assert_eq!(f[0], 0xFD, "a record that does not start with a frame: torn");
            let len = 12 + usize::from(f[1]);
            assert!(f.len() >= len, "a frame cut short: torn");
            assert!(f[2..len].iter().all(|b| *b == f[2]), "a frame made of two records: torn");
            out.push(f[..len].to_vec());
            rest = &f[len..];
        }
        out
    }

    /// The disk fills at odd offsets (mid-record) and frees again, several times:
    /// the file holds every record whose write succeeded, whole and in order, and
    /// none of those that failed.
    #[test]
    fn a_disk_that_fills_and_frees_leaves_no_torn_record() {
        let disk = Disk::default();
        let mut tlog = Tlog::from_writer(disk.clone());
        let mut kept = Vec::new();
        let mut failed = 0;
        for round in 0..6u8 {
            // Room for part of the buffer: the fill lands inside a record.
            disk.free(3000 + 977 * usize::from(round));
            for i in 0..400u16 {
                let f = frame((i % 250) as u8 + 1, (i % 200) as u8 + 1 + round);
                match tlog.record(&f) {
                    Ok(()) => kept.push(f),
                    Err(_) => failed += 1,
                }
            }
            let _ = tlog.flush();
        }
        disk.free(usize::MAX);
        tlog.flush().unwrap();
        assert!(failed > 0, "the disk never filled");
        let written = records(&disk.contents());
        assert_eq!(written.len(), kept.len(), "{failed} records failed");
        assert!(written == kept, "the records that succeeded are not the file's, in order");
    }
}
