//! Controller builds: requests merged while one is under way, finished builds
//! swapped into the loop, and the commands that waited on them answered.

use super::*;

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
    /// Asks for a controller with `change` applied to the one flying (or to the
    /// build under way, which this request supersedes). Inline, the build is done
    /// and decided here; threaded, a parameter write is answered InProgress.
    pub(super) fn request_build(&mut self, change: Change) -> CommandOutcome {
        let mut p = self.pending.take().unwrap_or_else(|| PendingBuild {
            generation: 0,
            kind: self.controller.kind(),
            settings: self.settings.clone(),
            refit: None,
            changes: Vec::new(),
            waiters: Vec::new(),
            label: "",
            clears_emergency: false,
        });
        if let Some(kind) = change.kind {
            p.kind = kind;
        }
        if let Some(settings) = change.settings {
            p.settings = settings;
        }
        if change.refit.is_some() {
            p.refit = change.refit;
        }
        p.clears_emergency |= change.clears_emergency;
        let threaded = self.builder.builds() == Builds::Threaded;
        let mut ticket = None;
        if let Some((index, value, name)) = change.param {
            p.changes.push((index, value));
            p.label = name;
            if threaded {
                let t = Ticket(self.next_ticket);
                self.next_ticket += 1;
                p.waiters.push(t);
                ticket = Some(t);
            }
        }
        self.generation += 1;
        p.generation = self.generation;
        let model = match p.refit {
            Some((airspeed_mps, altitude_m)) => ModelSource::Refit { airspeed_mps, altitude_m },
            None => ModelSource::Fitted(Box::new(self.lpv.clone())),
        };
        // A refit alone may fall back to the MPC; a write asked for its controller.
        let mpc_fallback = p.changes.is_empty();
        let request = BuildRequest { generation: p.generation, kind: p.kind, settings: p.settings.clone(), model, mpc_fallback };
        self.pending = Some(p);
        match (self.builder.submit(request), ticket) {
            (Some(result), _) => match self.finish_build(result) {
                Some(Err(reason)) => CommandOutcome::denied(reason),
                _ => CommandOutcome::Accepted,
            },
            (None, Some(ticket)) => CommandOutcome::InProgress { ticket },
            (None, None) => CommandOutcome::Accepted,
        }
    }

    /// Takes the builds finished since the last sample.
    pub(super) fn collect_builds(&mut self) {
        while let Some(result) = self.builder.poll() {
            self.finish_build(result);
        }
    }

    /// Swaps a finished build in, or says why not, and answers the commands that
    /// waited on it. None for a result a newer request superseded.
    pub(super) fn finish_build(&mut self, result: BuildResult) -> Option<Result<(), String>> {
        let current = self.pending.as_ref().map(|p| p.generation);
        if current != Some(result.generation) && !matches!(result.result, Err(BuildError::Stopped)) {
            return None;
        }
        let p = self.pending.take()?;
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
            self.outcomes.push_back((t, outcome));
        }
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
        if p.clears_emergency && self.emergency {
            self.emergency = false;
            self.notify(Severity::Notice, "Controller emergency cleared by CTRL_TYPE".into());
        }
    }

    /// Drops the build under way; the commands waiting on it fail with `reason`.
    pub(super) fn drop_pending(&mut self, reason: &str) {
        if let Some(p) = self.pending.take() {
            for &t in &p.waiters {
                self.outcomes.push_back((t, CommandOutcome::failed(format!("{} refused: {reason}", p.label))));
            }
        }
    }

    pub(super) fn replace_controller(&mut self, controller: Controller) {
        let old = self.controller.stats();
        self.retired_stats.failures += old.failures;
        self.retired_stats.fallbacks += old.fallbacks;
        self.retired_stats.solves += old.solves;
        self.controller = controller;
        self.controller.set_solver_fault(self.solver_fault);
        self.unsolved_run = 0;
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
        let (airspeed, altitude) = self.pending.as_ref().and_then(|p| p.refit).unwrap_or((self.lpv.airspeed, self.lpv.altitude));
        if (airspeed_mps - airspeed).abs() < REFIT_AIRSPEED_MPS && (altitude_m - altitude).abs() < REFIT_ALTITUDE_M {
            return;
        }
        self.request_build(Change { refit: Some((airspeed_mps, altitude_m)), ..Change::default() });
    }
}
