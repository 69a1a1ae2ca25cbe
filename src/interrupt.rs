//! Stopping a headless run (`morphsim fly`) cleanly: SIGINT, SIGTERM and SIGHUP set a
//! flag that the flight loop reads every step, so the flight ends where it is, its
//! files (the summary marked interrupted, the CSV so far) are written and renamed, and
//! no temporary file is left. A second signal ends the process at once.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Exit code of a run ended by a signal (128 + SIGINT's 2, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// Whether a stop was asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Starts listening for the signals, on a thread of its own; once handlers are in
/// place the default (killing the process mid-write) no longer applies.
pub fn install() -> std::io::Result<()> {
    let (ready_tx, ready_rx) = std::sync::mpsc::sync_channel::<std::io::Result<()>>(1);
    std::thread::Builder::new().name("signals".into()).spawn(move || {
        let runtime = match tokio::runtime::Builder::new_current_thread().enable_io().build() {
            Ok(r) => r,
            Err(e) => {
                let _ = ready_tx.send(Err(e));
                return;
            }
        };
        runtime.block_on(async move {
            #[cfg(unix)]
            {
                use tokio::signal::unix::{signal, SignalKind};
                let mut streams = Vec::new();
                for kind in [SignalKind::interrupt(), SignalKind::terminate(), SignalKind::hangup()] {
                    match signal(kind) {
                        Ok(s) => streams.push(s),
                        Err(e) => {
                            let _ = ready_tx.send(Err(e));
                            return;
                        }
                    }
                }
                let _ = ready_tx.send(Ok(()));
                let [int, term, hup] = &mut streams[..] else { return };
                loop {
                    tokio::select! {
                        _ = int.recv() => {}
                        _ = term.recv() => {}
                        _ = hup.recv() => {}
                    }
                    if REQUESTED.swap(true, Ordering::Relaxed) {
                        std::process::exit(i32::from(EXIT_INTERRUPTED));
                    }
                }
            }
            #[cfg(not(unix))]
            {
                let _ = ready_tx.send(Ok(()));
                loop {
                    let _ = tokio::signal::ctrl_c().await;
                    if REQUESTED.swap(true, Ordering::Relaxed) {
                        std::process::exit(i32::from(EXIT_INTERRUPTED));
                    }
                }
            }
        });
    })?;
    ready_rx.recv().unwrap_or(Ok(()))
}
