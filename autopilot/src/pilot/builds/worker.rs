//! Controller builds (a new controller kind, new settings, an LPV refit at a new
//! operating point) away from the control loop. Building a robust controller's
//! terminal sets takes tenths of a second in a release build and seconds in a
//! debug one, many control samples; the controller in the loop keeps flying
//! meanwhile and the autopilot swaps the new one in at a sample boundary.
//!
//! [`Builds`] says where a build runs:
//! - [`Builds::Inline`]: at the request, on the caller's thread. The swap then
//!   happens at the request too, so a run replays bit for bit (headless
//!   flights, lockstep tests).
//! - [`Builds::Threaded`]: on one worker thread owned by the [`Builder`], fed
//!   by a bounded `std::sync::mpsc` channel of one request and answering on a
//!   bounded channel of one result. Only the newest request matters: the worker
//!   drops requests that a newer one has overtaken, and the builder keeps at
//!   most one request waiting for the worker. The swap happens at the first
//!   sample after the result arrives (wall-clock dependent, so not replayable).
//!
//! A request carries everything a build needs (the aircraft stays with the
//! worker), so the worker shares nothing with the control loop.

use std::sync::mpsc::{self, Receiver, SyncSender, TryRecvError, TrySendError};
use std::thread::JoinHandle;

use sim::lpv::{LpvError, LpvModel};
use sim::Aircraft;
use thiserror::Error;

use crate::control::{ControlError, Controller, ControllerKind, ControllerSettings};

/// Where controller builds run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Builds {
    /// At the request, on the caller's thread: deterministic.
    #[default]
    Inline,
    /// On the builder's worker thread, swapped in when done.
    Threaded,
}

/// The LPV model a build uses.
#[derive(Clone, Debug)]
pub enum ModelSource {
    /// This model, already fitted.
    Fitted(Box<LpvModel>),
    /// Fit a new model at this operating point (m/s, m).
    Refit { airspeed_mps: f64, altitude_m: f64 },
}

/// What to build.
#[derive(Clone, Debug)]
pub struct BuildRequest {
    /// Tells a result from those of requests it superseded.
    pub generation: u64,
    pub kind: ControllerKind,
    pub settings: ControllerSettings,
    pub model: ModelSource,
    /// Where `kind` cannot be built, build the MPC instead (and say why).
    pub mpc_fallback: bool,
}

/// A built controller and the model it was built on.
#[derive(Debug)]
pub struct Built {
    pub controller: Controller,
    pub lpv: LpvModel,
    /// Why the MPC was built instead of the kind asked for.
    pub fell_back: Option<String>,
}

#[derive(Debug, Error)]
pub enum BuildError {
    #[error("LPV refit failed: {0}")]
    Lpv(#[from] LpvError),
    #[error("{0}")]
    Control(#[from] ControlError),
    #[error("controller builder stopped")]
    Stopped,
}

/// One request's answer.
#[derive(Debug)]
pub struct BuildResult {
    pub generation: u64,
    pub result: Result<Built, BuildError>,
}

/// Builds what `request` asks for.
pub fn build(request: &BuildRequest, aircraft: &Aircraft) -> Result<Built, BuildError> {
    let lpv = match &request.model {
        ModelSource::Fitted(m) => (**m).clone(),
        ModelSource::Refit { airspeed_mps, altitude_m } => LpvModel::fit(aircraft, *airspeed_mps, *altitude_m, 1)?.model,
    };
    match Controller::new(request.kind, &request.settings, &lpv, aircraft) {
        Ok(controller) => Ok(Built { controller, lpv, fell_back: None }),
        Err(e) if request.mpc_fallback && request.kind != ControllerKind::Mpc => {
            let controller = Controller::new(ControllerKind::Mpc, &request.settings, &lpv, aircraft)?;
            let at = format!("{:.0} m, {:.1} m/s", lpv.altitude, lpv.airspeed);
            let why = format!("{} unavailable at {at} ({e}): MPC flies", request.kind.as_str().to_uppercase());
            Ok(Built { controller, lpv, fell_back: Some(why) })
        }
        Err(e) => Err(e.into()),
    }
}

struct Worker {
    requests: SyncSender<BuildRequest>,
    results: Receiver<BuildResult>,
    /// Detached on drop: the worker ends when its request channel closes, after
    /// the build it may be in.
    _thread: JoinHandle<()>,
    /// The newest request the worker has not taken yet.
    waiting: Option<BuildRequest>,
}

/// Runs controller builds inline or on its worker thread (see the module docs).
pub struct Builder {
    aircraft: Aircraft,
    worker: Option<Worker>,
}

impl std::fmt::Debug for Builder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Builder").field("threaded", &self.worker.is_some()).finish_non_exhaustive()
    }
}

impl Builder {
    /// A builder for `aircraft`; with [`Builds::Threaded`] it starts its worker
    /// (if the thread cannot be started, builds run inline).
    pub fn new(aircraft: Aircraft, builds: Builds) -> Self {
        let worker = match builds {
            Builds::Inline => None,
            Builds::Threaded => spawn(aircraft.clone()),
        };
        Self { aircraft, worker }
    }

    pub fn builds(&self) -> Builds {
        if self.worker.is_some() {
            Builds::Threaded
        } else {
            Builds::Inline
        }
    }

    /// Starts `request`. Inline, the result is returned at once; threaded, it
    /// comes from [`Builder::poll`] later, and a request still waiting for the
    /// worker is dropped for this one.
    pub fn submit(&mut self, request: BuildRequest) -> Option<BuildResult> {
        let Some(worker) = &mut self.worker else {
            let generation = request.generation;
            return Some(BuildResult { generation, result: build(&request, &self.aircraft) });
        };
        worker.waiting = Some(request);
        worker.hand_over()
    }

    /// The next finished build, without blocking.
    pub fn poll(&mut self) -> Option<BuildResult> {
        let worker = self.worker.as_mut()?;
        if let Some(failed) = worker.hand_over() {
            return Some(failed);
        }
        match worker.results.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                // A panicked build: say so to whoever waits, then build inline.
                self.worker = None;
                Some(BuildResult { generation: u64::MAX, result: Err(BuildError::Stopped) })
            }
        }
    }
}

impl Worker {
    /// Passes the waiting request on if the worker's slot is free. A closed
    /// channel (the worker is gone) answers the request with [`BuildError::Stopped`].
    fn hand_over(&mut self) -> Option<BuildResult> {
        let request = self.waiting.take()?;
        match self.requests.try_send(request) {
            Ok(()) => None,
            Err(TrySendError::Full(r)) => {
                self.waiting = Some(r);
                None
            }
            Err(TrySendError::Disconnected(r)) => {
                Some(BuildResult { generation: r.generation, result: Err(BuildError::Stopped) })
            }
        }
    }
}

fn spawn(aircraft: Aircraft) -> Option<Worker> {
    let (requests, inbox) = mpsc::sync_channel::<BuildRequest>(1);
    let (outbox, results) = mpsc::sync_channel::<BuildResult>(1);
    let thread = std::thread::Builder::new()
        .name("controller-builder".into())
        .spawn(move || {
            while let Ok(mut request) = inbox.recv() {
                // Only the newest request matters.
                while let Ok(newer) = inbox.try_recv() {
                    request = newer;
                }
                let result = build(&request, &aircraft);
                if outbox.send(BuildResult { generation: request.generation, result }).is_err() {
                    return;
                }
            }
        })
        .ok()?;
    Some(Worker { requests, results, _thread: thread, waiting: None })
}
