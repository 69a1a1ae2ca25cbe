//! Logging to stderr that never takes the flight down and never blocks it: log lines
//! go into a bounded queue that one writer thread drains to stderr, so a stderr pipe
//! nobody reads (`morphsim serve 2>&1 | sleep 3600`) stalls only that thread; a full
//! queue drops lines, counted ([`lines_dropped`]), as the tlog counts its losses. A
//! closed or broken stderr (`morphsim serve 2>&1 | head`) makes lines go nowhere,
//! counted ([`write_errors`]); colour codes only when stderr is a terminal.
//!
//! On a terminal, `serve` keeps a status line at the bottom ([`show_status`]): every
//! log line is queued above it, and the line redrawn after it, under one lock so the
//! two never interleave.

use std::io::{self, IsTerminal as _, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, SyncSender, TrySendError};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// Log lines that could not be written.
static WRITE_ERRORS: AtomicU64 = AtomicU64::new(0);
/// Log lines dropped because the queue was full (stderr not read fast enough).
static DROPPED: AtomicU64 = AtomicU64::new(0);
/// Writes queued, and writes the writer thread has finished (written or failed).
static QUEUED: AtomicU64 = AtomicU64::new(0);
static DONE: AtomicU64 = AtomicU64::new(0);
/// The writer thread's queue, once [`init`] has started it.
static QUEUE: OnceLock<SyncSender<Vec<u8>>> = OnceLock::new();
/// The status line shown below the log (empty: none).
static STATUS: Mutex<String> = Mutex::new(String::new());
/// Whether a status line may be shown: stderr is a terminal, the log is text, not quiet.
static STATUS_ALLOWED: AtomicBool = AtomicBool::new(false);

/// Writes waiting for stderr at most (about 100 KB of log): beyond it lines are dropped.
pub const QUEUE_WRITES: usize = 1024;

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

/// Log lines dropped since the start because stderr was not read fast enough.
pub fn lines_dropped() -> u64 {
    DROPPED.load(Ordering::Relaxed)
}

/// Waits until everything queued has been written, or `timeout` has passed (stderr
/// not read): what is still queued then is lost with the process. Call before exit.
pub fn drain(timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while DONE.load(Ordering::Acquire) < QUEUED.load(Ordering::Acquire) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Starts the writer thread, once; without it (it could not start) writes are direct.
fn start_writer() {
    QUEUE.get_or_init(|| {
        let (tx, rx) = mpsc::sync_channel::<Vec<u8>>(QUEUE_WRITES);
        let spawned = std::thread::Builder::new().name("log".into()).spawn(move || {
            for buf in rx {
                let mut stderr = io::stderr().lock();
                if stderr.write_all(&buf).and_then(|()| stderr.flush()).is_err() {
                    WRITE_ERRORS.fetch_add(1, Ordering::Relaxed);
                }
                DONE.fetch_add(1, Ordering::Release);
            }
        });
        // Without the thread its receiver is dropped: every send is then written direct.
        drop(spawned);
        tx
    });
}

/// Installs the global subscriber, once: `RUST_LOG` filter (default `info`; `warn`
/// when quiet), stderr through [`Stderr`].
pub fn init(options: LogOptions) {
    start_writer();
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
    enqueue(format!("{ERASE_LINE}{line}").into_bytes());
}

/// Erases the status line (before the shutdown summary).
pub fn clear_status() {
    let mut status = STATUS.lock().unwrap_or_else(|e| e.into_inner());
    if !status.is_empty() {
        status.clear();
        enqueue(ERASE_LINE.as_bytes().to_vec());
    }
}

/// Writes one line of an error to stderr; a failed write is counted, not fatal.
pub fn eprint_line(line: &str) {
    let _ = Stderr.write_all(format!("{line}\n").as_bytes());
}

/// Hands `buf` to the writer thread; a full queue drops it, counted. Before the
/// writer runs (an error before [`init`]) it is written here.
fn enqueue(buf: Vec<u8>) {
    let Some(queue) = QUEUE.get() else {
        if io::stderr().write_all(&buf).is_err() {
            WRITE_ERRORS.fetch_add(1, Ordering::Relaxed);
        }
        return;
    };
    QUEUED.fetch_add(1, Ordering::AcqRel);
    match queue.try_send(buf) {
        Ok(()) => {}
        Err(TrySendError::Full(_)) => {
            DROPPED.fetch_add(1, Ordering::Relaxed);
            DONE.fetch_add(1, Ordering::Release);
        }
        Err(TrySendError::Disconnected(buf)) => {
            DONE.fetch_add(1, Ordering::Release);
            if io::stderr().write_all(&buf).is_err() {
                WRITE_ERRORS.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}

/// stderr through the writer thread's queue: failures are counted and reported as
/// success, so that the subscriber neither panics, retries nor waits; log lines go
/// above the status line.
#[derive(Debug, Clone, Copy)]
pub struct Stderr;

impl Write for Stderr {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let status = STATUS.lock().unwrap_or_else(|e| e.into_inner());
        if status.is_empty() {
            enqueue(buf.to_vec());
        } else {
            // One write: the erase, the line and the redrawn status line stay together.
            let mut all = Vec::with_capacity(ERASE_LINE.len() + buf.len() + status.len());
            all.extend_from_slice(ERASE_LINE.as_bytes());
            all.extend_from_slice(buf);
            if buf.ends_with(b"\n") {
                all.extend_from_slice(status.as_bytes());
            }
            enqueue(all);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}
