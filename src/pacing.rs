//! The driver that runs a vehicle on its own thread behind the MAVLink bridge:
//! steps, forwards notices, reached items and the final outcomes of commands
//! answered in progress (parameters published first), publishes telemetry, and
//! paces simulation time against the wall clock. The vehicle itself is
//! clock-free; pacing is this loop's alone.
//!
//! Commands are answered between steps (parameters published before each reply),
//! and in real time as soon as they arrive: while the loop waits for the next
//! step's wall time it wakes for each command, so an answer does not wait up to a
//! step. Simulation time stands still between steps, so a command changes the
//! flight from the next step on, whenever in the wait it came: the same commands
//! at the same simulation times fly the same flight, paced or in lockstep. The
//! vehicle decides and carries out a command in one call ([`Vehicle::command`]),
//! so its answer says what it does.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use autopilot::vehicle::{Vehicle, VehicleCommand};
use mavlink_bridge::link::{CommandRequest, COMMAND_QUEUE};
use mavlink_bridge::VehicleEnd;

use crate::dataflash::FlightLog;

/// Lowest and highest accepted speed-up.
pub const SPEEDUP_RANGE: (f64, f64) = (0.1, 100.0);

/// If the loop falls this far behind the wall clock (a slow step, a suspended process)
/// it re-anchors instead of racing to catch up.
const MAX_LAG: Duration = Duration::from_millis(500);

/// How simulation time advances against the wall clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pacing {
    /// `speedup` times faster than the wall clock (clamped to [`SPEEDUP_RANGE`]).
    Paced { speedup: f64 },
    /// As fast as the steps go, for at most `steps` steps: lockstep with the caller,
    /// which gets the same trajectory as a paced run of the same commands.
    Lockstep { steps: u64 },
}

/// Runs `vehicle` until `stop` is set, the bridge goes away, or a lockstep budget is
/// spent. Meant to be the body of the vehicle thread.
pub fn run<V: Vehicle>(vehicle: &mut V, end: &mut VehicleEnd, pacing: Pacing, stop: &AtomicBool) {
    run_logged(vehicle, end, pacing, stop, None);
}

/// [`run`], writing the flight to a DataFlash log: parameters and mission at the
/// start and when a command changes them, every text, and the flight after each step.
pub fn run_logged<V: Vehicle>(
    vehicle: &mut V,
    end: &mut VehicleEnd,
    pacing: Pacing,
    stop: &AtomicBool,
    mut log: Option<&mut FlightLog>,
) {
    let (speedup, budget) = match pacing {
        Pacing::Paced { speedup } => (speedup.clamp(SPEEDUP_RANGE.0, SPEEDUP_RANGE.1), None),
        Pacing::Lockstep { steps } => (SPEEDUP_RANGE.1, Some(steps)),
    };
    // A non-finite or absurd step must not panic the thread: fall back to 1 ms.
    let step_wall = Duration::try_from_secs_f64((vehicle.step_s() / speedup).max(1e-6)).unwrap_or(Duration::from_millis(1));
    vehicle.set_pace(speedup);
    end.publish(&vehicle.telemetry());
    end.publish_params(vehicle.params());
    end.publish_mission(vehicle.mission());
    if let Some(log) = log.as_deref_mut() {
        let t = vehicle.telemetry().time_s;
        log.params(t, vehicle.params());
        log.mission(t, vehicle.mission());
    }
    let mut next = Instant::now();
    let mut steps = 0u64;
    while !stop.load(Ordering::Relaxed) && !end.bridge_gone() && budget.is_none_or(|b| steps < b) {
        // At most a queue's worth: commands that keep coming wait for the next step.
        for _ in 0..COMMAND_QUEUE {
            let Some(request) = end.try_recv() else { break };
            answer(vehicle, end, request, log.as_deref_mut());
        }
        vehicle.step();
        steps += 1;
        // The log's snapshot: computed only when there is a log.
        let logged = log.is_some().then(|| vehicle.telemetry());
        while let Some(notice) = vehicle.poll_notice() {
            if let (Some(log), Some(t)) = (log.as_deref_mut(), &logged) {
                log.text(t.time_s, &notice.text);
            }
            end.notify(notice);
        }
        if let (Some(log), Some(t)) = (log.as_deref_mut(), &logged) {
            log.step(t, mavlink_bridge::identity::custom_mode(t.mode) as u8);
        }
        while let Some(seq) = vehicle.poll_reached() {
            end.item_reached(seq);
        }
        end.publish(&vehicle.telemetry());
        let mut republished = false;
        while end.follow_up_room() {
            let Some((ticket, outcome)) = vehicle.poll_outcome() else {
                break;
            };
            if !republished {
                // After telemetry and parameters, so that whoever hears the outcome of a
                // write that waited for a build sees its effect.
                end.publish_params(vehicle.params());
                republished = true;
            }
            end.follow_up(ticket, outcome);
        }
        if budget.is_some() {
            continue;
        }
        next += step_wall;
        while let Some(request) = end.recv_until(next) {
            answer(vehicle, end, request, log.as_deref_mut());
        }
        let now = Instant::now();
        if now.saturating_duration_since(next) > MAX_LAG {
            next = now;
        }
    }
}

/// Carries out one command between steps and replies with its outcome, after
/// publishing what it changed: parameters, the mission, and telemetry (the mode,
/// the setpoints, the current item), so that whatever the bridge sends after the
/// reply already shows the command, though the next step is still to come.
fn answer<V: Vehicle>(vehicle: &mut V, end: &VehicleEnd, request: CommandRequest, log: Option<&mut FlightLog>) {
    let mission_command = matches!(
        request.command,
        VehicleCommand::SetMission(_) | VehicleCommand::ClearMission | VehicleCommand::SetCurrentItem(_)
    );
    let param = match request.command {
        VehicleCommand::SetParam { index, .. } => Some(index),
        _ => None,
    };
    let outcome = vehicle.command(request.command.clone());
    end.publish_params(vehicle.params());
    if mission_command {
        end.publish_mission(vehicle.mission());
    }
    if let Some(log) = log {
        let t = vehicle.telemetry().time_s;
        let params = vehicle.params();
        if let Some((d, value)) = param.and_then(|i| Some((params.descriptor(i)?, params.value(i)?))) {
            log.param(t, d.name, value);
        }
        if mission_command && matches!(request.command, VehicleCommand::SetMission(_) | VehicleCommand::ClearMission) {
            log.mission(t, vehicle.mission());
        }
    }
    end.publish(&vehicle.telemetry());
    request.reply(outcome);
}
