//! Logging to stderr that never takes the flight down: a closed or broken stderr
//! (`morphsim serve 2>&1 | head`, a restarted log collector) makes log lines go
//! nowhere, counted, instead of panicking in the subscriber; colour codes only when
//! stderr is a terminal.
//!
//! On a terminal, `serve` keeps a status line at the bottom ([`show_status`]): every
//! log line is written above it, and the line redrawn after it, under one lock so the
//! two never interleave.

use std::io::{self, IsTerminal as _, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

/// Log lines that could not be written.
static WRITE_ERRORS: AtomicU64 = AtomicU64::new(0);
/// The status line shown below the log (empty: none).
static STATUS: Mutex<String> = Mutex::new(String::new());
/// Whether a status line may be shown: stderr is a terminal, the log is text, not quiet.
static STATUS_ALLOWED: AtomicBool = AtomicBool::new(false);

/// Erases the terminal line the cursor is on and returns to its start.
const ERASE_LINE: &str = "\r\x1b[2K";

/// How log lines are written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines (colour only on a terminal).
    #[default]
    Text,
    /// One JSON object per line (for log collectors).
    Json,
}

/// What the command line asks of the log.
#[derive(Debug, Clone, Copy, Default)]
pub struct LogOptions {
    /// Only warnings and errors (over `RUST_LOG`).
    pub quiet: bool,
    pub format: LogFormat,
}

/// Log lines lost to a failed stderr since the start.
pub fn write_errors() -> u64 {
    WRITE_ERRORS.load(Ordering::Relaxed)
}

/// Installs the global subscriber, once: `RUST_LOG` filter (default `info`; `warn`
/// when quiet), stderr through [`Stderr`].
pub fn init(options: LogOptions) {
    let filter = if options.quiet {
        tracing_subscriber::EnvFilter::new("warn")
    } else {
        tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"))
    };
    let terminal = io::stderr().is_terminal();
    let builder = tracing_subscriber::fmt().with_env_filter(filter).with_writer(|| Stderr);
    match options.format {
        LogFormat::Text => builder.with_ansi(terminal).init(),
        LogFormat::Json => builder.json().with_current_span(false).with_span_list(false).init(),
    }
    STATUS_ALLOWED.store(terminal && options.format == LogFormat::Text && !options.quiet, Ordering::Relaxed);
}

/// Whether [`show_status`] draws anything (stderr is a terminal, text log, not quiet).
pub fn status_line_allowed() -> bool {
    STATUS_ALLOWED.load(Ordering::Relaxed)
}

/// Draws `line` as the status line, in place of the previous one.
pub fn show_status(line: &str) {
    if !status_line_allowed() {
        return;
    }
    let mut status = STATUS.lock().unwrap_or_else(|e| e.into_inner());
    status.clear();
    status.push_str(line);
    write_counted(format!("{ERASE_LINE}{line}").as_bytes());
    flush_counted();
}

/// Erases the status line (before the shutdown summary).
pub fn clear_status() {
    let mut status = STATUS.lock().unwrap_or_else(|e| e.into_inner());
    if !status.is_empty() {
        status.clear();
        write_counted(ERASE_LINE.as_bytes());
        flush_counted();
    }
}

/// Writes one line of an error to stderr; a failed write is counted, not fatal.
pub fn eprint_line(line: &str) {
    let _ = Stderr.write_all(format!("{line}\n").as_bytes());
}

fn write_counted(buf: &[u8]) {
    if io::stderr().write_all(buf).is_err() {
        WRITE_ERRORS.fetch_add(1, Ordering::Relaxed);
    }
}

fn flush_counted() {
    if io::stderr().flush().is_err() {
        WRITE_ERRORS.fetch_add(1, Ordering::Relaxed);
    }
}

/// stderr whose failures are counted and reported as success, so that the
/// subscriber neither panics nor retries; log lines go above the status line.
#[derive(Debug, Clone, Copy)]
pub struct Stderr;

impl Write for Stderr {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let status = STATUS.lock().unwrap_or_else(|e| e.into_inner());
        if status.is_empty() {
            write_counted(buf);
        } else {
            write_counted(ERASE_LINE.as_bytes());
            write_counted(buf);
            if buf.ends_with(b"\n") {
                write_counted(status.as_bytes());
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        flush_counted();
        Ok(())
    }
}
