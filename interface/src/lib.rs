//! The vehicle's boundary as plain data: what a ground link may ask of the vehicle
//! ([`VehicleCommand`]), what it answers ([`CommandOutcome`]), what it reports each step
//! ([`VehicleTelemetry`]) and its tunable parameters ([`ParamTable`]).
//!
//! No MAVLink, no sockets, no clocks here. The MAVLink bridge translates messages into
//! these types; the fixed-step vehicle loop consumes [`VehicleCommand`]s between steps,
//! answers each with one [`CommandOutcome`], and publishes a [`VehicleTelemetry`]
//! snapshot after every step. SI units and radians throughout; degrees appear only in
//! names ending `_deg` (geographic coordinates).
//!
//! Parameter writes are checked here ([`ParamTable::set`] against their descriptors),
//! and the parameters define the [`SetpointLimits`]; setpoints are checked by the
//! autopilot against those limits and the xi-dependent flight envelope
//! (the autopilot's setpoint module). Both give reasons that name the violated limit, so a ground
//! station can be told why without the bridge knowing any ranges.

//!
//! Neither the controllers nor MAVLink are known here: the autopilot implements this
//! boundary and re-exports it as `autopilot::vehicle`; the bridge depends on it alone.

pub mod arming;
pub mod battery;
pub mod command;
pub mod controller;
pub mod defaults;
pub mod fence;
pub mod mode;
pub mod names;
pub mod notice;
pub mod params;
pub mod rc;
pub mod telemetry;

pub use arming::ArmingCheck;
pub use command::*;
pub use controller::{ControllerKind, UnknownControllerKind};
pub use defaults::default_params;
pub use mode::*;
pub use notice::*;
pub use params::*;
pub use telemetry::*;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_params_are_valid() {
        let table = ParamTable::new(default_params()).expect("valid");
        assert!(table.len() > 20);
        for name in [
            names::MORPH_XI,
            names::MORPH_RATE,
            names::MORPH_SERVO_CH,
            names::CTRL_TYPE,
            names::AIRSPEED_MIN,
            names::AIRSPEED_MAX,
            names::AIRSPEED_CRUISE,
            names::ROLL_LIMIT_DEG,
            names::NAVL1_PERIOD,
            names::NAVL1_DAMPING,
            names::WP_RADIUS,
            names::WP_LOITER_RAD,
        ] {
            assert!(table.index_of(name).is_some(), "{name}");
        }
        let limits = table.setpoint_limits([-400.0, 9000.0]);
        assert_eq!(
            limits,
            SetpointLimits { altitude_min_m: -400.0, altitude_max_m: 9000.0, airspeed_min_mps: 25.0, airspeed_max_mps: 60.0 }
        );
    }

    #[test]
    fn rejected_write_keeps_old_value() {
        let mut table = ParamTable::with_defaults();
        let i = table.index_of(names::MORPH_XI).expect("exists");
        assert_eq!(table.set(i, 0.5), Ok(0.5));
        assert!(matches!(table.set(i, 1.5), Err(ParamError::OutOfRange { .. })));
        assert!(matches!(table.set(i, f64::NAN), Err(ParamError::NonFinite { .. })));
        assert_eq!(table.value(i), Some(0.5));
        let c = table.index_of(names::CTRL_TYPE).expect("exists");
        assert!(matches!(table.set(c, 1.5), Err(ParamError::NotInteger { .. })));
        assert!(matches!(table.set_by_name("NOPE", 1.0), Err(ParamError::Unknown { .. })));
        let old = table.set_by_name("ARSPD_CRUISE", 40.0).unwrap_err().to_string();
        assert_eq!(old, "ARSPD_CRUISE is now AIRSPEED_CRUISE, as on ArduPlane 4.5");
        for (old, _) in names::RENAMED {
            assert!(matches!(table.lookup(old), Err(ParamError::Renamed { .. })), "{old}");
        }
        assert_eq!(table.set(999, 1.0), Err(ParamError::BadIndex { index: 999 }));
    }

    #[test]
    fn bad_descriptors_are_refused() {
        let mut d = default_params();
        d.push(d[0].clone());
        assert!(matches!(ParamTable::new(d), Err(ParamError::Duplicate { .. })));
        let mut d = default_params();
        d[0].name = "A_NAME_LONGER_THAN_16";
        assert!(matches!(ParamTable::new(d), Err(ParamError::BadName { .. })));
        let mut d = default_params();
        d[0].default = 99.0;
        assert!(matches!(ParamTable::new(d), Err(ParamError::BadDefault { .. })));
    }

    #[test]
    fn downrange_moves_along_heading() {
        let home = Home { heading_rad: 0.0, ..Home::default() };
        let (lat, lon) = home.position_at(1000.0);
        // 1 km north at 47.4 deg is 1000 m over the WGS-84 meridian radius 6 370 064 m.
        assert!((lat - home.lat_deg - 0.0089945).abs() < 1e-6);
        assert!((lon - home.lon_deg).abs() < 1e-12);
        let east = Home { heading_rad: std::f64::consts::FRAC_PI_2, ..home };
        let (lat, lon) = east.position_at(1000.0);
        // Due east is a great circle, which leaves the parallel toward the equator:
        // by d^2 tan(lat) / 2N = 8 cm (7.6e-7 deg) after 1 km at 47.4 deg.
        assert!(lat < home.lat_deg && (lat - home.lat_deg).abs() < 1e-6, "{lat}");
        assert!(lon > home.lon_deg);
    }

    #[test]
    fn every_autopilot_name_has_a_descriptor() {
        let table = ParamTable::with_defaults();
        let names: Vec<&str> = include_str!("names.rs")
            .lines()
            .filter_map(|l| l.trim().strip_prefix("pub const ")?.split('"').nth(1))
            // The simulation's and the stored ArduPlane parameters have their
            // descriptors in the vehicle crate, which checks them.
            .filter(|n| !n.starts_with("SIM_") && !matches!(*n, "SYSID_THISMAV" | "BATT_CAPACITY"))
            .collect();
        assert!(names.len() > 40, "parsed only {} names", names.len());
        let missing: Vec<&str> = names.iter().copied().filter(|n| table.get(n).is_none()).collect();
        assert!(missing.is_empty(), "names without a built-in descriptor: {missing:?}");
        assert!(table.read(names::AIRSPEED_CRUISE).is_finite());
    }
}
