//! Tunable parameters: descriptors, the table, checked writes.

use std::sync::OnceLock;

use missions::Mission;
use thiserror::Error;

use crate::{default_params, names, SetpointLimits};

/// The mission of a vehicle that has none.
pub(crate) static NO_MISSION: Mission = Mission { items: Vec::new() };

/// Longest parameter name MAVLink carries (PARAM_VALUE.param_id is 16 bytes).
pub const PARAM_NAME_MAX: usize = missions::params::NAME_MAX_CHARS;

/// Whether a parameter holds a real number or an integer (an enum index, a count, a
/// channel), and of which width: ArduPilot's type, which PARAM_VALUE carries.
/// Integers travel as floats (ArduPilot's C-cast encoding) but must be whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// Any finite value in range (REAL32).
    Float,
    /// A whole number in range (INT32).
    Int,
    /// A whole number in range (INT8).
    Int8,
    /// A whole number in range (INT16).
    Int16,
}

impl ParamKind {
    /// Whether values must be whole.
    pub fn is_integer(self) -> bool {
        self != ParamKind::Float
    }

    /// The parameter table's "type" column.
    pub fn label(self) -> &'static str {
        match self {
            ParamKind::Float => "float",
            ParamKind::Int => "int32",
            ParamKind::Int8 => "int8",
            ParamKind::Int16 => "int16",
        }
    }

    /// The range the type itself holds (what ArduPilot accepts for a parameter
    /// it only stores).
    pub fn type_range(self) -> (f64, f64) {
        match self {
            ParamKind::Float => (-f64::from(f32::MAX), f64::from(f32::MAX)),
            ParamKind::Int => (f64::from(i32::MIN), f64::from(i32::MAX)),
            ParamKind::Int8 => (f64::from(i8::MIN), f64::from(i8::MAX)),
            ParamKind::Int16 => (f64::from(i16::MIN), f64::from(i16::MAX)),
        }
    }
}

/// One parameter: its name, range, default and documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDescriptor {
    /// ASCII upper-case name, at most [`PARAM_NAME_MAX`] characters.
    pub name: &'static str,
    /// Float or integer.
    pub kind: ParamKind,
    /// Value at start-up.
    pub default: f64,
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// Unit as shown to the user ("m", "m/s", "s", "" for none).
    pub unit: &'static str,
    /// One line of documentation; says how the meaning differs from ArduPlane's or
    /// SITL's where [`Counterpart`] says it does.
    pub description: &'static str,
    /// The ArduPilot parameter of the same name, if any.
    pub counterpart: Counterpart,
}

/// How a parameter relates to the ArduPilot parameter of the same name, so a saved
/// ArduPlane file and a script written for ArduPlane mean the same here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Counterpart {
    /// No ArduPilot parameter: morphsim's own name and meaning.
    MorphsimOnly,
    /// ArduPlane 4.5's name, unit and meaning (the range and default may differ: they
    /// are this aircraft's).
    ArduPlane,
    /// ArduPlane 4.5's name and unit; the meaning differs as the description says.
    ArduPlaneDiffers,
    /// ArduPlane's name, type and SITL default for hardware morphsim does not have
    /// (serial ports, sensors' calibration, the board): stored and read back, with
    /// no effect, as ArduPlane stores whatever a PARAM_SET of its type holds.
    ArduPlaneStored,
    /// ArduPilot SITL's simulation parameter: name, unit and meaning.
    Sitl,
    /// ArduPilot SITL's name; the meaning differs as the description says.
    SitlDiffers,
}

impl Counterpart {
    /// The parameter table's "ArduPilot" column.
    pub fn label(self) -> &'static str {
        match self {
            Counterpart::MorphsimOnly => "morphsim only",
            Counterpart::ArduPlane => "ArduPlane 4.5",
            Counterpart::ArduPlaneDiffers => "ArduPlane 4.5, meaning differs",
            Counterpart::ArduPlaneStored => "ArduPlane 4.5, stored, no effect",
            Counterpart::Sitl => "ArduPilot SITL",
            Counterpart::SitlDiffers => "ArduPilot SITL, meaning differs",
        }
    }
}

impl ParamDescriptor {
    /// Checks `value` against this descriptor.
    pub fn check(&self, value: f64) -> Result<(), ParamError> {
        if !value.is_finite() {
            return Err(ParamError::NonFinite { name: self.name });
        }
        if value < self.min || value > self.max {
            return Err(ParamError::OutOfRange { name: self.name, value, min: self.min, max: self.max });
        }
        if self.kind.is_integer() && value.fract() != 0.0 {
            return Err(ParamError::NotInteger { name: self.name, value });
        }
        Ok(())
    }
}

/// Why a parameter table could not be built or written.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// No parameter of that name.
    #[error("no parameter {name}")]
    Unknown { name: String },
    /// A name morphsim used before it took ArduPlane 4.5's.
    #[error("{name} is now {now}, as on ArduPlane 4.5")]
    Renamed { name: String, now: &'static str },
    /// No parameter at that index.
    #[error("no parameter at index {index}")]
    BadIndex { index: usize },
    /// NaN or infinite.
    #[error("{name}: value is not finite")]
    NonFinite { name: &'static str },
    /// Outside the descriptor's range.
    #[error("{name} {value} outside [{min}, {max}]")]
    OutOfRange { name: &'static str, value: f64, min: f64, max: f64 },
    /// An integer parameter given a fraction.
    #[error("{name} must be a whole number, got {value}")]
    NotInteger { name: &'static str, value: f64 },
    /// A descriptor whose name MAVLink cannot carry.
    #[error("parameter name {name:?} is empty, longer than 16 or not upper-case ASCII")]
    BadName { name: &'static str },
    /// Two descriptors with one name.
    #[error("parameter {name} defined twice")]
    Duplicate { name: &'static str },
    /// A descriptor whose default is outside its own range.
    #[error("parameter {name}: default {default} outside [{min}, {max}]")]
    BadDefault { name: &'static str, default: f64, min: f64, max: f64 },
}

/// The vehicle's parameters: fixed descriptors (count and indices never change while
/// the vehicle runs, as the MAVLink parameter protocol requires) and current values.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamTable {
    descriptors: Vec<ParamDescriptor>,
    values: Vec<f64>,
}

impl ParamTable {
    /// Builds a table at its defaults, checking every descriptor.
    pub fn new(descriptors: Vec<ParamDescriptor>) -> Result<Self, ParamError> {
        for (i, d) in descriptors.iter().enumerate() {
            let name_ok = !d.name.is_empty()
                && d.name.len() <= PARAM_NAME_MAX
                && d.name.bytes().all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_');
            if !name_ok {
                return Err(ParamError::BadName { name: d.name });
            }
            if descriptors[..i].iter().any(|e| e.name == d.name) {
                return Err(ParamError::Duplicate { name: d.name });
            }
            if d.check(d.default).is_err() {
                return Err(ParamError::BadDefault { name: d.name, default: d.default, min: d.min, max: d.max });
            }
        }
        let values = descriptors.iter().map(|d| d.default).collect();
        Ok(ParamTable { descriptors, values })
    }

    /// The autopilot's parameters ([`default_params`]) at their defaults.
    pub fn with_defaults() -> Self {
        // The built-in list is checked by a unit test, so this cannot fail at run time.
        match Self::new(default_params()) {
            Ok(table) => table,
            Err(e) => unreachable!("built-in parameter list is invalid: {e}"),
        }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.descriptors.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.descriptors.is_empty()
    }

    /// Index of the parameter called `name` (exact, case-sensitive as MAVLink is).
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.descriptors.iter().position(|d| d.name == name)
    }

    /// Descriptor at `index`.
    pub fn descriptor(&self, index: usize) -> Option<&ParamDescriptor> {
        self.descriptors.get(index)
    }

    /// Current value at `index`.
    pub fn value(&self, index: usize) -> Option<f64> {
        self.values.get(index).copied()
    }

    /// Current value of `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.index_of(name).and_then(|i| self.value(i))
    }

    /// The value of `name`, or its built-in default ([`default_params`]) when this
    /// table does not hold it: the descriptor is the only place a default is written.
    /// NaN for a name that has no descriptor anywhere (a test checks every name has one).
    pub fn read(&self, name: &str) -> f64 {
        self.get(name).or_else(|| builtin().get(name)).unwrap_or(f64::NAN)
    }

    /// The built-in default of `name` ([`default_params`]; NaN for a name without a
    /// descriptor), for settings structs whose defaults are parameters'.
    pub fn default_of(name: &str) -> f64 {
        builtin().get(name).unwrap_or(f64::NAN)
    }

    /// Descriptors and values in index order.
    pub fn iter(&self) -> impl Iterator<Item = (&ParamDescriptor, f64)> {
        self.descriptors.iter().zip(self.values.iter().copied())
    }

    /// Writes `value` at `index` if the descriptor accepts it; on error the old value
    /// stays. Returns the value now held.
    pub fn set(&mut self, index: usize, value: f64) -> Result<f64, ParamError> {
        let descriptor = self.descriptors.get(index).ok_or(ParamError::BadIndex { index })?;
        descriptor.check(value)?;
        self.values[index] = value;
        Ok(value)
    }

    /// The index of `name`, or why there is none (an old name says its new one).
    pub fn lookup(&self, name: &str) -> Result<usize, ParamError> {
        self.index_of(name).ok_or_else(|| match names::renamed(name) {
            Some(now) => ParamError::Renamed { name: name.to_owned(), now },
            None => ParamError::Unknown { name: name.to_owned() },
        })
    }

    /// Writes `value` to the parameter called `name`.
    pub fn set_by_name(&mut self, name: &str, value: f64) -> Result<f64, ParamError> {
        let index = self.lookup(name)?;
        self.set(index, value)
    }

    /// The setpoint limits: the airspeeds the parameters define, altitudes in
    /// `altitude_range_m` (m AMSL: [`VehicleTelemetry::altitude_range_m`]).
    pub fn setpoint_limits(&self, altitude_range_m: [f64; 2]) -> SetpointLimits {
        let [altitude_min_m, altitude_max_m] = altitude_range_m;
        SetpointLimits {
            altitude_min_m,
            altitude_max_m,
            airspeed_min_mps: self.read(names::AIRSPEED_MIN),
            airspeed_max_mps: self.read(names::AIRSPEED_MAX),
        }
    }
}

/// The built-in table, built once.
fn builtin() -> &'static ParamTable {
    static BUILTIN: OnceLock<ParamTable> = OnceLock::new();
    BUILTIN.get_or_init(ParamTable::with_defaults)
}
