//! Controller builds: a build under way always finishes and lands; requests made
//! meanwhile are merged into one next build, started when it lands; finished builds
//! are swapped into the loop, and the commands that waited on them answered. So a
//! stream of writes cannot starve a build, and each write waits for at most the build
//! under way and its own.
//!
//! The controller runs every `CTRL_TS` seconds on the LPV model fitted at the
//! current reference; its output is held in between. Switching controllers
//! (`CTRL_TYPE`), retuning them (`CTRL_*`, `RMPC_DELTA`, the limit
//! `AIRSPEED_MAX`) and refitting the LPV model when the reference has
//! moved ([`REFIT_AIRSPEED_MPS`], [`REFIT_ALTITUDE_M`]) build a new controller
//! through [`crate::pilot::builds::worker`]: inline at the request ([`Builds::Inline`], the
//! default: replayable), or on the builder's thread while the current controller
//! keeps flying ([`Builds::Threaded`], [`Autopilot::set_builds`]), swapped in at
//! the first sample after it is done. A parameter write that needs a build is
//! answered [`CommandOutcome::InProgress`] when threaded; its final outcome
//! ([`Autopilot::poll_outcome`]) is Accepted once the new controller flies, with
//! the parameter changed at that moment, or Failed with the reason, the previous
//! controller and parameter kept. Builds asked for while one is under way are
//! merged into one request (the newest controller kind, settings and operating
//! point, every write still waiting), which supersedes the older one; its outcome
//! answers every command it merged. A refit that cannot build the selected robust
//! controller builds the MPC instead and says why; one that cannot build at all
//! keeps the controller and its model.

pub mod worker;

use super::*;

/// Controller builds: the builder, the build under way and the one queued behind it, and the outcomes of the commands they answer.
pub(in crate::pilot) struct BuildQueue {
    pub(in crate::pilot) builder: Builder,
    /// The controller build under way, if any.
    pub(in crate::pilot) pending: Option<PendingBuild>,
    /// The writes made while it is under way, merged into the build that follows it.
    pub(in crate::pilot) queued: Option<PendingBuild>,
    /// Generation of the newest build request.
    pub(in crate::pilot) generation: u64,
    pub(in crate::pilot) next_ticket: u64,
    /// Final outcomes of commands answered InProgress, oldest first.
    pub(in crate::pilot) outcomes: VecDeque<(Ticket, CommandOutcome)>,
}

/// A controller build under way and what waits on it.
#[derive(Debug)]
pub(super) struct PendingBuild {
    pub(super) generation: u64,
    pub(super) kind: ControllerKind,
    pub(super) settings: ControllerSettings,
    /// Operating point being refitted (airspeed, altitude); None: the current model.
    pub(super) refit: Option<(f64, f64)>,
    /// Parameter writes (index, value) that take effect with the new controller.
    pub(super) changes: Vec<(usize, f64)>,
    /// Commands answered InProgress that this build decides.
    pub(super) waiters: Vec<Ticket>,
    /// The parameter of the newest write, for the reason of a refusal.
    pub(super) label: &'static str,
    /// The operator chose the controller (`CTRL_TYPE`): a controller emergency ends with the swap.
    pub(super) clears_emergency: bool,
    /// A write asked for `kind` / new `settings` (a queued build recomputes the rest
    /// from the parameters when it starts, on whatever the build before it left).
    pub(super) kind_asked: bool,
    pub(super) settings_asked: bool,
}

impl PendingBuild {
    fn on(kind: ControllerKind, settings: ControllerSettings) -> Self {
        PendingBuild {
            generation: 0,
            kind,
            settings,
            refit: None,
            changes: Vec::new(),
            waiters: Vec::new(),
            label: "",
            clears_emergency: false,
            kind_asked: false,
            settings_asked: false,
        }
    }

    /// Merges `change` in; the ticket its write is answered by, threaded.
    fn merge(&mut self, change: Change, ticket: impl FnOnce() -> Option<Ticket>) -> Option<Ticket> {
        if let Some(kind) = change.kind {
            self.kind = kind;
            self.kind_asked = true;
        }
        if let Some(settings) = change.settings {
            self.settings = settings;
            self.settings_asked = true;
        }
        if change.refit.is_some() {
            self.refit = change.refit;
        }
        self.clears_emergency |= change.clears_emergency;
        let (index, value, name) = change.param?;
        self.changes.push((index, value));
        self.label = name;
        let t = ticket();
        self.waiters.extend(t);
        t
    }
}

/// What one request changes in the controller to build.
#[derive(Debug, Default)]
pub(super) struct Change {
    pub(super) kind: Option<ControllerKind>,
    pub(super) settings: Option<ControllerSettings>,
    pub(super) refit: Option<(f64, f64)>,
    /// The parameter write asking for it; None for a refit.
    pub(super) param: Option<(usize, f64, &'static str)>,
    pub(super) clears_emergency: bool,
}

impl Autopilot {
    /// Asks for a controller with `change` applied to the one flying (or, inline, to
    /// the one asked for last). Inline, the build is done and decided here; threaded,
    /// a parameter write is answered InProgress, and while a build is under way the
    /// change joins the next one.
    pub(super) fn request_build(&mut self, change: Change) -> CommandOutcome {
        let threaded = self.build_queue.builder.builds() == Builds::Threaded;
        let mut next_ticket = self.build_queue.next_ticket;
        let ticket_of = || {
            threaded.then(|| {
                let t = Ticket(next_ticket);
                next_ticket += 1;
                t
            })
        };
        if threaded && self.build_queue.pending.is_some() {
            let mut q = match self.build_queue.queued.take() {
                Some(q) => q,
                None => {
                    let p = self.build_queue.pending.as_ref().map(|p| (p.kind, p.settings.clone()));
                    let (kind, settings) = p.unwrap_or_else(|| (self.controller.kind(), self.settings.clone()));
                    PendingBuild::on(kind, settings)
                }
            };
            let ticket = q.merge(change, ticket_of);
            self.build_queue.next_ticket = next_ticket;
            self.build_queue.queued = Some(q);
            return match ticket {
                Some(ticket) => CommandOutcome::InProgress { ticket },
                None => CommandOutcome::Accepted,
            };
        }
        let mut p =
            self.build_queue.pending.take().unwrap_or_else(|| PendingBuild::on(self.controller.kind(), self.settings.clone()));
        let ticket = p.merge(change, ticket_of);
        self.build_queue.next_ticket = next_ticket;
        match (self.submit_build(p), ticket) {
            (Some(result), _) => match self.finish_build(result) {
                Some(Err(reason)) => CommandOutcome::denied(reason),
                _ => CommandOutcome::Accepted,
            },
            (None, Some(ticket)) => CommandOutcome::InProgress { ticket },
            (None, None) => CommandOutcome::Accepted,
        }
    }

    /// Makes `p` the build under way and hands it to the builder; inline, its result.
    fn submit_build(&mut self, mut p: PendingBuild) -> Option<BuildResult> {
        self.build_queue.generation += 1;
        p.generation = self.build_queue.generation;
        let model = match p.refit {
            Some((airspeed_mps, altitude_m)) => ModelSource::Refit { airspeed_mps, altitude_m },
            None => ModelSource::Fitted(Box::new(self.lpv.clone())),
        };
        // A refit alone may fall back to the MPC; a write asked for its controller.
        let mpc_fallback = p.changes.is_empty();
        let request = BuildRequest { generation: p.generation, kind: p.kind, settings: p.settings.clone(), model, mpc_fallback };
        self.build_queue.pending = Some(p);
        self.build_queue.builder.submit(request)
    }

    /// Starts the build the writes made while the last one was under way asked for,
    /// on what that one left: its kind and settings are taken again from the
    /// parameters with these writes applied.
    fn start_queued(&mut self) {
        let Some(mut q) = self.build_queue.queued.take() else {
            return;
        };
        if !q.kind_asked {
            q.kind = self.controller.kind();
        }
        if q.settings_asked {
            let mut params = self.params.clone();
            for &(i, v) in &q.changes {
                let _ = params.set(i, v);
            }
            match controller_settings(&params, &self.envelope) {
                Ok(settings) => q.settings = settings,
                Err(e) => {
                    for &t in &q.waiters {
                        self.build_queue.outcomes.push_back((t, CommandOutcome::failed(format!("{} refused: {e}", q.label))));
                    }
                    return;
                }
            }
        } else {
            q.settings = self.settings.clone();
        }
        if let Some(result) = self.submit_build(q) {
            self.finish_build(result);
        }
    }

    /// Takes the builds finished since the last sample.
    pub(super) fn collect_builds(&mut self) {
        while let Some(result) = self.build_queue.builder.poll() {
            self.finish_build(result);
        }
    }

    /// Swaps a finished build in, or says why not, and answers the commands that
    /// waited on it. None for a result a newer request superseded.
    pub(super) fn finish_build(&mut self, result: BuildResult) -> Option<Result<(), String>> {
        let current = self.build_queue.pending.as_ref().map(|p| p.generation);
        if current != Some(result.generation) && !matches!(result.result, Err(BuildError::Stopped)) {
            return None;
        }
        let p = self.build_queue.pending.take()?;
        let decided = match result.result {
            Ok(built) => {
                self.swap_in(&p, built);
                Ok(())
            }
            Err(e) if p.changes.is_empty() => {
                let text = match &e {
                    BuildError::Control(_) => format!("Controller kept its model: {e}"),
                    _ => e.to_string(),
                };
                self.notify(Severity::Warning, text);
                if let Some((airspeed, altitude)) = p.refit {
                    // Do not retry every sample: move the fit point.
                    self.lpv.airspeed = airspeed;
                    self.lpv.altitude = altitude;
                }
                Err(e.to_string())
            }
            Err(e) => Err(format!("{} refused: {e}", p.label)),
        };
        for &t in &p.waiters {
            let outcome = match &decided {
                Ok(()) => CommandOutcome::Accepted,
                Err(reason) => CommandOutcome::failed(reason.clone()),
            };
            self.build_queue.outcomes.push_back((t, outcome));
        }
        self.start_queued();
        Some(decided)
    }

    /// Puts a built controller in the loop with the writes that waited for it.
    pub(super) fn swap_in(&mut self, p: &PendingBuild, built: Built) {
        let from = self.controller.kind();
        for &(i, v) in &p.changes {
            let _ = self.params.set(i, v);
        }
        if let Ok(s) = setpoint_settings(&self.params, self.altitude_range_m()) {
            // Checked when the writes were made.
            let _ = self.setpoints.set_settings(s);
        }
        self.settings = p.settings.clone();
        self.lpv = built.lpv;
        let kind = built.controller.kind();
        self.replace_controller(built.controller);
        if let Some(why) = built.fell_back {
            self.notify(Severity::Warning, why);
        } else if kind != from {
            self.notify(Severity::Notice, format!("Controller {}", kind.as_str().to_uppercase()));
        }
        if p.clears_emergency && self.protection.emergency {
            self.protection.emergency = false;
            self.notify(Severity::Notice, "Controller emergency cleared by CTRL_TYPE".into());
        }
    }

    /// Drops the build under way; the commands waiting on it fail with `reason`.
    pub(super) fn drop_pending(&mut self, reason: &str) {
        for p in [self.build_queue.pending.take(), self.build_queue.queued.take()].into_iter().flatten() {
            for &t in &p.waiters {
                self.build_queue.outcomes.push_back((t, CommandOutcome::failed(format!("{} refused: {reason}", p.label))));
            }
        }
    }

    pub(super) fn replace_controller(&mut self, controller: Controller) {
        let old = self.controller.stats();
        self.retired_stats.failures += old.failures;
        self.retired_stats.fallbacks += old.fallbacks;
        self.retired_stats.solves += old.solves;
        self.retired_stats.fast_path += old.fast_path;
        self.retired_stats.active_set += old.active_set;
        self.retired_stats.refuted += old.refuted;
        self.retired_stats.steps += old.steps;
        self.controller = controller;
        self.controller.set_solver_fault(self.solver_fault);
        self.protection.unsolved_run = 0;
        // Run the new controller at the next step.
        self.tick = 0;
    }

    /// Re-fits the LPV model at the reference when it has moved far from the fit
    /// point (or from the point a refit under way is for).
    pub(super) fn reschedule(&mut self) {
        let r = self.setpoints.reference();
        self.refit_if_far(r.airspeed, r.altitude);
    }

    /// Re-fits the LPV model at (m/s, m) when that is [`REFIT_AIRSPEED_MPS`] or
    /// [`REFIT_ALTITUDE_M`] from the fit point (or from a refit under way).
    pub(super) fn refit_if_far(&mut self, airspeed_mps: f64, altitude_m: f64) {
        let (airspeed, altitude) = [&self.build_queue.queued, &self.build_queue.pending]
            .into_iter()
            .find_map(|p| p.as_ref().and_then(|p| p.refit))
            .unwrap_or((self.lpv.airspeed, self.lpv.altitude));
        if (airspeed_mps - airspeed).abs() < REFIT_AIRSPEED_MPS && (altitude_m - altitude).abs() < REFIT_ALTITUDE_M {
            return;
        }
        self.request_build(Change { refit: Some((airspeed_mps, altitude_m)), ..Change::default() });
    }
}

impl Autopilot {
    /// Where controller builds run from now on. A build under way is dropped
    /// (its commands are answered Failed): call this before flying.
    pub fn set_builds(&mut self, builds: Builds) {
        if builds != self.build_queue.builder.builds() {
            self.drop_pending("controller builder replaced");
            self.build_queue.builder = Builder::new(self.aircraft.clone(), builds);
        }
    }
    pub fn builds(&self) -> Builds {
        self.build_queue.builder.builds()
    }
    /// Whether a controller build is under way.
    pub fn building(&self) -> bool {
        self.build_queue.pending.is_some()
    }
    /// The next final outcome of a command answered [`CommandOutcome::InProgress`].
    pub fn poll_outcome(&mut self) -> Option<(Ticket, CommandOutcome)> {
        self.build_queue.outcomes.pop_front()
    }
}
