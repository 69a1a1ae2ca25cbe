//! The bounded channels between the async bridge and the synchronous vehicle thread.
//! [`VehicleEnd`] is the vehicle thread's end; the driver that paces the vehicle
//! (`morphsim::pacing`) is the binary's, not the bridge's.
//!
//! - commands: bounded `mpsc` of [`CommandRequest`], each with a `oneshot` reply, so
//!   every command gets exactly one outcome (a dropped reply reads as "vehicle gone").
//!   Submitting also wakes the vehicle thread if it waits for its next step
//!   ([`VehicleEnd::recv_until`]), so a command is answered when it arrives;
//! - telemetry: a `watch` holding the latest [`VehicleTelemetry`] (latest value wins:
//!   the bridge samples it at its stream rates, never queues stale snapshots);
//! - parameters: a `watch` of the [`ParamTable`], republished after every command and
//!   before its reply, so a PARAM_VALUE sent after the reply holds the new value;
//! - notices: a bounded `mpsc` of operator [`Notice`]s (dropped, and counted, if full);
//! - mission: a `watch` of the loaded [`Mission`], republished after every command and
//!   before its reply (missions change only on commands), so a download after a
//!   successful upload serves the new mission;
//! - reached: a bounded `mpsc` of completed mission items (mission numbering), for
//!   MISSION_ITEM_REACHED (dropped, and counted, if full, like notices);
//! - follow-ups: a bounded `mpsc` of the final outcomes of commands the vehicle
//!   answered [`CommandOutcome::InProgress`], by ticket (the bridge gives up on a
//!   ticket after its own timeout, so one lost to a full queue is still answered).
//!
//! The tokio channel types are used from the vehicle thread through their blocking-free
//! methods (`try_recv`, `send_replace`, `try_send`), so the vehicle needs no runtime.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::thread::Thread;
use std::time::Instant;

use interface::{CommandOutcome, Notice, ParamTable, Ticket, VehicleCommand, VehicleTelemetry};
use missions::Mission;
use tokio::sync::{mpsc, oneshot, watch};

/// Commands that may wait for the vehicle at once. A ground station sends a handful a
/// second; more than this in flight means the vehicle thread is stuck.
pub const COMMAND_QUEUE: usize = 32;
/// Notices that may wait for the bridge.
pub const NOTICE_QUEUE: usize = 32;

/// One command on its way to the vehicle, with the slot for its answer.
#[derive(Debug)]
pub struct CommandRequest {
    /// What is asked.
    pub command: VehicleCommand,
    reply: oneshot::Sender<CommandOutcome>,
}

impl CommandRequest {
    /// Answers the command. The bridge may have given up waiting; that is not an error
    /// for the vehicle.
    pub fn reply(self, outcome: CommandOutcome) {
        let _ = self.reply.send(outcome);
    }
}

/// The bridge's end of the link.
#[derive(Debug)]
pub struct BridgeLink {
    pub(crate) commands: CommandSender,
    pub(crate) telemetry: watch::Receiver<VehicleTelemetry>,
    pub(crate) params: watch::Receiver<ParamTable>,
    pub(crate) notices: mpsc::Receiver<Notice>,
    pub(crate) mission: watch::Receiver<Mission>,
    pub(crate) reached: mpsc::Receiver<u16>,
    pub(crate) follow_ups: mpsc::Receiver<(Ticket, CommandOutcome)>,
}

/// Why a command could not be handed to the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SubmitError {
    /// The queue is full: the vehicle is not keeping up.
    #[error("vehicle busy")]
    Busy,
    /// The vehicle thread has stopped.
    #[error("vehicle stopped")]
    Gone,
}

/// The thread that waits for commands between steps, set by its first wait: a
/// submitted command unparks it.
type Doorbell = Arc<OnceLock<Thread>>;

/// Hands commands to the vehicle.
#[derive(Debug, Clone)]
pub struct CommandSender {
    queue: mpsc::Sender<CommandRequest>,
    doorbell: Doorbell,
}

impl CommandSender {
    /// Queues `command` without waiting and wakes the vehicle thread; the receiver
    /// yields its outcome.
    pub fn submit(&self, command: VehicleCommand) -> Result<oneshot::Receiver<CommandOutcome>, SubmitError> {
        let (reply, rx) = oneshot::channel();
        match self.queue.try_send(CommandRequest { command, reply }) {
            Ok(()) => {
                if let Some(vehicle_thread) = self.doorbell.get() {
                    vehicle_thread.unpark();
                }
                Ok(rx)
            }
            Err(mpsc::error::TrySendError::Full(_)) => Err(SubmitError::Busy),
            Err(mpsc::error::TrySendError::Closed(_)) => Err(SubmitError::Gone),
        }
    }
}

impl BridgeLink {
    /// Queues `command` without waiting; the receiver yields its outcome.
    pub fn submit(&self, command: VehicleCommand) -> Result<oneshot::Receiver<CommandOutcome>, SubmitError> {
        self.commands.submit(command)
    }

    /// The latest telemetry snapshot.
    pub fn telemetry(&self) -> VehicleTelemetry {
        *self.telemetry.borrow()
    }

    /// A receiver of the telemetry snapshots the vehicle publishes, for observers
    /// beside the bridge (a test, a run summary) that must not go through MAVLink.
    pub fn watch_telemetry(&self) -> watch::Receiver<VehicleTelemetry> {
        self.telemetry.clone()
    }

    /// A receiver of the parameter table the vehicle publishes.
    pub fn watch_params(&self) -> watch::Receiver<ParamTable> {
        self.params.clone()
    }
}

/// The vehicle thread's end of the link.
#[derive(Debug)]
pub struct VehicleEnd {
    commands: mpsc::Receiver<CommandRequest>,
    doorbell: Doorbell,
    telemetry: watch::Sender<VehicleTelemetry>,
    params: watch::Sender<ParamTable>,
    notices: mpsc::Sender<Notice>,
    dropped_notices: AtomicU64,
    mission: watch::Sender<Mission>,
    reached: mpsc::Sender<u16>,
    follow_ups: mpsc::Sender<(Ticket, CommandOutcome)>,
}

impl VehicleEnd {
    /// The next queued command, without blocking.
    pub fn try_recv(&mut self) -> Option<CommandRequest> {
        self.commands.try_recv().ok()
    }

    /// The next queued command, waiting for one until `deadline` (the next step's
    /// wall time); `None` once the deadline has passed, even with commands queued, so
    /// that a flood of commands cannot hold the step back (they wait for
    /// [`VehicleEnd::try_recv`] before it). Call from the vehicle thread only: the
    /// first thread that waits is the one a submitted command wakes.
    pub fn recv_until(&mut self, deadline: Instant) -> Option<CommandRequest> {
        self.doorbell.get_or_init(std::thread::current);
        loop {
            let now = Instant::now();
            if now >= deadline {
                return None;
            }
            // A command submitted after this check unparks the thread, so the park
            // below returns at once: none is left waiting for the deadline.
            if let Ok(request) = self.commands.try_recv() {
                return Some(request);
            }
            std::thread::park_timeout(deadline - now);
        }
    }

    /// Replaces the published telemetry (no allocation: the snapshot is `Copy`).
    pub fn publish(&self, telemetry: &VehicleTelemetry) {
        self.telemetry.send_replace(*telemetry);
    }

    /// Replaces the published parameter table. Call before replying to a command that
    /// may have changed a parameter.
    pub fn publish_params(&self, params: &ParamTable) {
        self.params.send_if_modified(|current| {
            if current == params {
                false
            } else {
                current.clone_from(params);
                true
            }
        });
    }

    /// Passes an operator notice to the bridge; drops it if the bridge is behind.
    pub fn notify(&self, notice: Notice) {
        if self.notices.try_send(notice).is_err() {
            self.dropped_notices.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Replaces the published mission if it changed. Call before replying to a
    /// command that may have changed it.
    pub fn publish_mission(&self, mission: &Mission) {
        self.mission.send_if_modified(|current| {
            if current == mission {
                false
            } else {
                current.clone_from(mission);
                true
            }
        });
    }

    /// Passes a completed mission item to the bridge; dropped if the bridge is behind.
    pub fn item_reached(&self, seq: u16) {
        if self.reached.try_send(seq).is_err() {
            self.dropped_notices.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Whether the bridge has room for a follow-up now: the vehicle keeps the rest
    /// queued for the next step rather than lose them (a burst of writes decided by
    /// one build answers them all at once).
    pub fn follow_up_room(&self) -> bool {
        self.follow_ups.capacity() > 0
    }

    /// Passes the final outcome of a command answered in progress to the bridge.
    pub fn follow_up(&self, ticket: Ticket, outcome: CommandOutcome) {
        if self.follow_ups.try_send((ticket, outcome)).is_err() {
            self.dropped_notices.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Whether the bridge has gone away (the vehicle thread should then stop).
    pub fn bridge_gone(&self) -> bool {
        self.commands.is_closed() && self.telemetry.is_closed()
    }
}

/// Creates both ends of the link, starting from `initial` and `params`.
pub fn vehicle_link(initial: VehicleTelemetry, params: ParamTable) -> (BridgeLink, VehicleEnd) {
    let (cmd_tx, cmd_rx) = mpsc::channel(COMMAND_QUEUE);
    let (tel_tx, tel_rx) = watch::channel(initial);
    let (par_tx, par_rx) = watch::channel(params);
    let (not_tx, not_rx) = mpsc::channel(NOTICE_QUEUE);
    let (mis_tx, mis_rx) = watch::channel(Mission::default());
    let (rea_tx, rea_rx) = mpsc::channel(NOTICE_QUEUE);
    let (fol_tx, fol_rx) = mpsc::channel(COMMAND_QUEUE);
    let doorbell = Doorbell::default();
    (
        BridgeLink {
            commands: CommandSender { queue: cmd_tx, doorbell: doorbell.clone() },
            telemetry: tel_rx,
            params: par_rx,
            notices: not_rx,
            mission: mis_rx,
            reached: rea_rx,
            follow_ups: fol_rx,
        },
        VehicleEnd {
            commands: cmd_rx,
            doorbell,
            telemetry: tel_tx,
            params: par_tx,
            notices: not_tx,
            dropped_notices: AtomicU64::new(0),
            mission: mis_tx,
            reached: rea_tx,
            follow_ups: fol_tx,
        },
    )
}

/// A flag shared between the thread that asks for a stop and the vehicle thread.
pub fn stop_flag() -> Arc<AtomicBool> {
    Arc::new(AtomicBool::new(false))
}
