//! The status line `serve` keeps at the bottom of a terminal: what the vehicle is
//! doing, in one line. Pure formatting; the terminal and its redraws are in
//! [`crate::logging`] and `serve`.

use autopilot::vehicle::VehicleTelemetry;

/// What the status line shows, taken from the telemetry and the bridge.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusInputs {
    /// Simulation time, s.
    pub time_s: f64,
    pub mode: &'static str,
    pub armed: bool,
    /// Altitude above home, m.
    pub altitude_rel_m: f64,
    /// True airspeed, m/s.
    pub airspeed_m_s: f64,
    /// Morphing ratio in [0, 1].
    pub xi: f64,
    pub controller: &'static str,
    /// Wall time of the last controller step, s.
    pub solve_time_s: f64,
    /// Controller steps that needed the fallback, since the start.
    pub fallbacks: u64,
    /// Ground stations and APIs heard recently.
    pub peers: usize,
    /// Simulation seconds per wall second, measured.
    pub speedup: f64,
}

impl StatusInputs {
    /// The status of `telemetry`, with the bridge's peer count and the measured speed-up.
    pub fn new(telemetry: &VehicleTelemetry, peers: usize, speedup: f64) -> Self {
        StatusInputs {
            time_s: telemetry.time_s,
            mode: telemetry.mode.name(),
            armed: telemetry.armed,
            altitude_rel_m: telemetry.altitude_amsl_m - telemetry.home.altitude_amsl_m,
            airspeed_m_s: telemetry.airspeed_mps,
            xi: telemetry.xi,
            controller: telemetry.controller.as_str(),
            solve_time_s: telemetry.ctrl_solve_time_s,
            fallbacks: telemetry.ctrl_fail_count,
            peers,
            speedup,
        }
    }
}

/// The status line, at most `width` characters (a longer line would wrap and the
/// redraw would then leave its head behind).
pub fn status_line(s: &StatusInputs, width: usize) -> String {
    let line = format!(
        "t {:.1} s | {} {} | {:.1} m above home | V {:.1} m/s | xi {:.2} | {} {:.2} ms, {} fallback{} | {} peer{} | x{:.1}",
        s.time_s,
        s.mode,
        if s.armed { "ARMED" } else { "disarmed" },
        s.altitude_rel_m,
        s.airspeed_m_s,
        s.xi,
        s.controller,
        s.solve_time_s * 1e3,
        s.fallbacks,
        if s.fallbacks == 1 { "" } else { "s" },
        s.peers,
        if s.peers == 1 { "" } else { "s" },
        s.speedup,
    );
    line.chars().take(width).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> StatusInputs {
        StatusInputs {
            time_s: 12.34,
            mode: "AUTO",
            armed: true,
            altitude_rel_m: 99.96,
            airspeed_m_s: 30.04,
            xi: 0.5,
            controller: "tube",
            solve_time_s: 0.000_123,
            fallbacks: 1,
            peers: 2,
            speedup: 3.98,
        }
    }

    #[test]
    fn the_status_line_names_every_field_with_its_unit() {
        assert_eq!(
            status_line(&inputs(), 200),
            "t 12.3 s | AUTO ARMED | 100.0 m above home | V 30.0 m/s | xi 0.50 | tube 0.12 ms, 1 fallback | 2 peers | x4.0"
        );
    }

    #[test]
    fn disarmed_and_plurals_read_right() {
        let s = StatusInputs { armed: false, fallbacks: 0, peers: 1, mode: "MANUAL", ..inputs() };
        let line = status_line(&s, 200);
        assert!(line.contains("MANUAL disarmed"), "{line}");
        assert!(line.contains("0 fallbacks") && line.contains("1 peer |"), "{line}");
    }

    #[test]
    fn the_status_line_never_exceeds_the_terminal_width() {
        assert_eq!(status_line(&inputs(), 20), "t 12.3 s | AUTO ARME");
        assert_eq!(status_line(&inputs(), 0), "");
    }
}
