//! Logging to stderr that never takes the flight down: a closed or broken stderr
//! (`morphsim serve 2>&1 | head`, a restarted log collector) makes log lines go
//! nowhere, counted, instead of panicking in the subscriber; colour codes only when
//! stderr is a terminal.

use std::io::{self, IsTerminal as _, Write};
use std::sync::atomic::{AtomicU64, Ordering};

/// Log lines that could not be written.
static WRITE_ERRORS: AtomicU64 = AtomicU64::new(0);

/// Log lines lost to a failed stderr since the start.
pub fn write_errors() -> u64 {
    WRITE_ERRORS.load(Ordering::Relaxed)
}

/// Installs the global subscriber: `RUST_LOG` filter (default `info`), stderr through
/// [`Stderr`].
pub fn init() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_ansi(io::stderr().is_terminal())
        .with_writer(|| Stderr)
        .init();
}

/// Writes one line of an error to stderr; a failed write is counted, not fatal.
pub fn eprint_line(line: &str) {
    let _ = Stderr.write_all(format!("{line}\n").as_bytes());
}

/// stderr whose failures are counted and reported as success, so that the
/// subscriber neither panics nor retries.
#[derive(Debug, Clone, Copy)]
pub struct Stderr;

impl Write for Stderr {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if io::stderr().write_all(buf).is_err() {
            WRITE_ERRORS.fetch_add(1, Ordering::Relaxed);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        if io::stderr().flush().is_err() {
            WRITE_ERRORS.fetch_add(1, Ordering::Relaxed);
        }
        Ok(())
    }
}
