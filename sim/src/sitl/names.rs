//! The names of the simulation's own parameters (ArduPilot SITL's `SIM_` prefix).

/// Inject the paper's periodic disturbance (1).
pub const SIM_DIST_ENABLE: &str = "SIM_DIST_ENABLE";
/// Peak periodic force on lift and drag, N.
pub const SIM_DIST_FORCE: &str = "SIM_DIST_FORCE";
/// Peak periodic pitching moment, N m.
pub const SIM_DIST_MOMENT: &str = "SIM_DIST_MOMENT";
/// Period of the periodic disturbance, s.
pub const SIM_DIST_PERIOD: &str = "SIM_DIST_PERIOD";
/// Steady wind speed, m/s.
pub const SIM_WIND_SPD: &str = "SIM_WIND_SPD";
/// Direction the steady wind blows from, deg clockwise from north.
pub const SIM_WIND_DIR: &str = "SIM_WIND_DIR";
/// Turbulence intensity (vertical gust, 1 sigma), m/s.
pub const SIM_WIND_TURB: &str = "SIM_WIND_TURB";
/// Mixed into the scenario's gust seed.
pub const SIM_SEED: &str = "SIM_SEED";
/// The day's temperature offset from ISA, deg C (a start condition).
pub const SIM_ISA_OFFSET: &str = "SIM_ISA_OFFSET";
/// Accept MAV_CMD_INJECT_FAILURE (PX4's SYS_FAILURE_EN).
pub const SIM_FAIL_EN: &str = "SIM_FAIL_EN";
/// Elevator fault: 0 healthy, 1 stuck, 2 limited.
pub const SIM_FLT_ELEV: &str = "SIM_FLT_ELEV";
/// Travel fraction of a limited elevator.
pub const SIM_FLT_ELEV_FR: &str = "SIM_FLT_ELEV_FR";
/// Largest throttle the engine delivers (0: thrust lost, 1: healthy).
pub const SIM_FLT_THR_MAX: &str = "SIM_FLT_THR_MAX";
/// Morph actuator jammed (1).
pub const SIM_FLT_MORPH: &str = "SIM_FLT_MORPH";
/// QP solver forced to fail (1).
pub const SIM_FLT_SOLVER: &str = "SIM_FLT_SOLVER";
/// Airspeed sensor noise, m/s (1 sigma).
pub const SIM_ARSPD_RND: &str = "SIM_ARSPD_RND";
/// Angle-of-attack sensor noise, deg.
pub const SIM_AOA_RND_DEG: &str = "SIM_AOA_RND_DEG";
/// Pitch-attitude noise, deg.
pub const SIM_ATT_RND_DEG: &str = "SIM_ATT_RND_DEG";
/// Gyro (pitch-rate) noise, deg/s.
pub const SIM_GYR_RND_DPS: &str = "SIM_GYR_RND_DPS";
/// Barometric altitude noise, m.
pub const SIM_BARO_RND: &str = "SIM_BARO_RND";

/// Every injected-fault parameter (SIM_FAIL_EN, the gate, is not a fault).
pub const FAULTS: [&str; 10] = [
    SIM_FLT_ELEV,
    SIM_FLT_ELEV_FR,
    SIM_FLT_THR_MAX,
    SIM_FLT_MORPH,
    SIM_FLT_SOLVER,
    SIM_ARSPD_RND,
    SIM_AOA_RND_DEG,
    SIM_ATT_RND_DEG,
    SIM_GYR_RND_DPS,
    SIM_BARO_RND,
];
