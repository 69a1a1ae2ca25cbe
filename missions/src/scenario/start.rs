//! Where and how a flight starts: `start` and `home`.

use serde::{Deserialize, Serialize};

use super::*;

/// Where the vehicle starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Start {
    /// In flight at the initial condition, armed.
    #[default]
    Air,
    /// At rest on the runway at home, along its heading, disarmed, engine idle.
    Ground,
}

impl std::str::FromStr for Start {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "air" => Ok(Start::Air),
            "ground" => Ok(Start::Ground),
            other => Err(format!("start {other:?}: air or ground")),
        }
    }
}

/// Home as ArduPilot SITL's `--home` takes it: `LAT,LON,ALT_M,HEADING_DEG`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct HomeLocation {
    /// Latitude, deg (WGS-84), -90..90.
    pub lat_deg: f64,
    /// Longitude, deg, -180..180.
    pub lon_deg: f64,
    /// Altitude above mean sea level, m (the runway's elevation).
    pub altitude_m: f64,
    /// Heading, deg clockwise from true north.
    pub heading_deg: f64,
}

impl std::str::FromStr for HomeLocation {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let fields: Vec<&str> = s.split(',').map(str::trim).collect();
        let [lat, lon, alt, heading] = fields[..] else {
            return Err(format!("home {s:?}: expected LAT,LON,ALT_M,HEADING_DEG"));
        };
        let number = |name: &str, v: &str| -> Result<f64, String> {
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(format!("home {s:?}: {name} {v:?} is not a finite number")),
            }
        };
        let home = HomeLocation {
            lat_deg: number("latitude", lat)?,
            lon_deg: number("longitude", lon)?,
            altitude_m: number("altitude", alt)?,
            heading_deg: number("heading", heading)?,
        };
        if !(-90.0..=90.0).contains(&home.lat_deg) {
            return Err(format!("home {s:?}: latitude {} outside -90..90", home.lat_deg));
        }
        if !(-180.0..=180.0).contains(&home.lon_deg) {
            return Err(format!("home {s:?}: longitude {} outside -180..180", home.lon_deg));
        }
        if !(FLOOR_M..=HOME_ALTITUDE_MAX_M).contains(&home.altitude_m) {
            return Err(format!("home {s:?}: altitude {} m outside {FLOOR_M}..{HOME_ALTITUDE_MAX_M}", home.altitude_m));
        }
        Ok(home)
    }
}

/// Highest home (runway) the model's atmosphere and envelope leave room above, m.
pub const HOME_ALTITUDE_MAX_M: f64 = 5000.0;

impl TryFrom<String> for HomeLocation {
    type Error = String;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<HomeLocation> for String {
    fn from(h: HomeLocation) -> Self {
        format!("{},{},{},{}", h.lat_deg, h.lon_deg, h.altitude_m, h.heading_deg)
    }
}
