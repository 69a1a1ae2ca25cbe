//! Mission files: QGroundControl `.plan` (JSON) and the MAVLink waypoint text
//! format `QGC WPL 110`, read into a [`Mission`] and the planned home. Both hold
//! MAVLink items by number, translated by [`crate::item`] like items that arrive
//! over the link. Errors name the file, the line or item, and the reason.
//!
//! `.plan` (dev.qgroundcontrol.com, "Plan File Format"): `fileType` must be
//! `"Plan"`; `mission.plannedHomePosition` is `[lat, lon, alt AMSL]`;
//! `mission.items` are `SimpleItem`s with `command`, `frame`, `params` (seven
//! numbers, `null` for NaN) and, for the terrain frame, `AMSLAltAboveTerrain`
//! (the AMSL altitude QGroundControl computed; used in its place). A DO_JUMP's

//!
//! `QGC WPL 110` (mavlink.io, "Mission Plain-Text File Format"): a header line,
//! then one item a line, tab (or space) separated: index, current, frame,
//! command, p1..p4, latitude, longitude, altitude, autocontinue. Indices count
//! from 0 without gaps. Line 0 is home when it is a NAV_WAYPOINT (as Mission
//! Planner and QGroundControl write it); its altitude is AMSL.
//!
//! Files carry no vehicle parameters, so DO_SET_SERVO is read on channel
//! [`DEFAULT_MORPH_SERVO_CH`] and DO_CHANGE_SPEED -2 is [`DEFAULT_CRUISE_MPS`]
//! (the defaults of `MORPH_SERVO_CH` and `AIRSPEED_CRUISE`). Ranges are checked
//! against the vehicle's limits with [`MissionFile::check`].

use std::path::Path;

use serde_json::Value;
use thiserror::Error;

use crate::item::{self, cmd, frame, ItemContext, RawItem};
use crate::mission::{Mission, MissionLimits, MAX_ITEMS};

/// DO_SET_SERVO channel of the morph in files (the default of `MORPH_SERVO_CH`).
pub const DEFAULT_MORPH_SERVO_CH: f64 = 9.0;
/// Airspeed of DO_CHANGE_SPEED -2 in files (the default of `AIRSPEED_CRUISE`), m/s.
pub const DEFAULT_CRUISE_MPS: f64 = 40.0;
/// MAV_FRAME_GLOBAL_TERRAIN_ALT, whose AMSL altitude `.plan` files also store.
const FRAME_TERRAIN_ALT: u8 = 10;

/// Where the mission was planned to start from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedHome {
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// m AMSL.
    pub altitude_m: f64,
}

impl PlannedHome {
    /// A home on the Earth: latitude within +-90 deg, longitude within +-180 deg, a
    /// finite altitude; the reason otherwise.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.lat_deg.is_finite() && self.lat_deg.abs() <= 90.0) {
            return Err(format!("home latitude {} deg is outside [-90, 90]", self.lat_deg));
        }
        if !(self.lon_deg.is_finite() && self.lon_deg.abs() <= 180.0) {
            return Err(format!("home longitude {} deg is outside [-180, 180]", self.lon_deg));
        }
        if !self.altitude_m.is_finite() {
            return Err(format!("home altitude {} m is not finite", self.altitude_m));
        }
        Ok(())
    }
}

/// A mission read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionFile {
    /// The file, as given.
    pub path: String,
    pub mission: Mission,
    pub home: Option<PlannedHome>,
    /// Where each item came from (`line 4`, `mission.items[2]`), for errors.
    pub sources: Vec<String>,
}

#[derive(Debug, Error)]
pub enum MissionFileError {
    #[error("cannot read mission {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("mission {path}: {reason}")]
    Format { path: String, reason: String },
    #[error("mission {path}, {at}: {reason}")]
    Item { path: String, at: String, reason: String },
}

fn format_err(path: &str, reason: impl Into<String>) -> MissionFileError {
    MissionFileError::Format { path: path.to_owned(), reason: reason.into() }
}

fn item_err(path: &str, at: &str, reason: impl std::fmt::Display) -> MissionFileError {
    MissionFileError::Item { path: path.to_owned(), at: at.to_owned(), reason: reason.to_string() }
}

fn context(home: Option<PlannedHome>) -> ItemContext {
    ItemContext {
        home_altitude_m: home.map(|h| h.altitude_m),
        morph_servo_channel: DEFAULT_MORPH_SERVO_CH,
        cruise_airspeed_mps: DEFAULT_CRUISE_MPS,
        first_seq: 1,
    }
}

/// Whether `text` looks like a mission file rather than a scenario (TOML).
pub fn looks_like_mission(path: &Path, text: &str) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let start = text.trim_start();
    matches!(ext, "plan" | "waypoints") || start.starts_with("QGC WPL") || start.starts_with('{')
}

impl MissionFile {
    /// Reads a `.plan` or `QGC WPL` file (told apart by content).
    pub fn from_file(path: &Path) -> Result<Self, MissionFileError> {
        let shown = path.display().to_string();
        let text = crate::scenario::read_bounded(path).map_err(|source| MissionFileError::Io { path: shown.clone(), source })?;
        Self::from_str_auto(&text, &shown)
    }

    /// Parses `text`: `QGC WPL` when it starts so, else `.plan` JSON.
    pub fn from_str_auto(text: &str, path: &str) -> Result<Self, MissionFileError> {
        if text.trim_start().starts_with("QGC WPL") {
            Self::from_wpl_str(text, path)
        } else {
            Self::from_plan_str(text, path)
        }
    }

    /// Parses a QGroundControl `.plan` file.
    pub fn from_plan_str(text: &str, path: &str) -> Result<Self, MissionFileError> {
        let root: Value = serde_json::from_str(text).map_err(|e| format_err(path, format!("not JSON: {e}")))?;
        if root.get("fileType").and_then(Value::as_str) != Some("Plan") {
            return Err(format_err(path, "`fileType` must be \"Plan\""));
        }
        let mission = root.get("mission").ok_or_else(|| format_err(path, "no `mission` object"))?;
        let home = match mission.get("plannedHomePosition") {
            None | Some(Value::Null) => None,
            Some(Value::Array(a)) if a.len() == 3 => {
                let n =
                    |i: usize| a[i].as_f64().ok_or_else(|| format_err(path, "`mission.plannedHomePosition` must hold 3 numbers"));
                let home = PlannedHome { lat_deg: n(0)?, lon_deg: n(1)?, altitude_m: n(2)? };
                home.validate().map_err(|reason| format_err(path, format!("`mission.plannedHomePosition`: {reason}")))?;
                Some(home)
            }
            Some(_) => return Err(format_err(path, "`mission.plannedHomePosition` must be [lat, lon, alt]")),
        };
        let top = mission.get("items").and_then(Value::as_array).ok_or_else(|| format_err(path, "no `mission.items` list"))?;
        // Survey and corridor scans (ComplexItem) carry the items QGroundControl
        // generated for them (TransectStyleComplexItem.Items): flown as those.
        let mut items: Vec<(&Value, String)> = Vec::with_capacity(top.len());
        for (i, it) in top.iter().enumerate() {
            let at = format!("mission.items[{i}]");
            if it.get("type").and_then(Value::as_str) != Some("ComplexItem") {
                items.push((it, at));
                continue;
            }
            let generated = it.get("TransectStyleComplexItem").and_then(|t| t.get("Items")).and_then(Value::as_array);
            let Some(generated) = generated else {
                let what = it.get("complexItemType").and_then(Value::as_str).unwrap_or("complex item");
                return Err(item_err(
                    path,
                    &at,
                    format!("{what} (ComplexItem) has no generated items; only surveys and corridor scans do"),
                ));
            };
            items.extend(generated.iter().enumerate().map(|(j, g)| (g, format!("{at}.TransectStyleComplexItem.Items[{j}]"))));
        }
        if items.len() > MAX_ITEMS {
            return Err(format_err(path, format!("{} items, at most {MAX_ITEMS} are accepted", items.len())));
        }
        // DO_JUMP names its target by doJumpId; items without one count from 1.
        let jump_ids: Vec<Option<f64>> = items.iter().map(|(it, _)| it.get("doJumpId").and_then(Value::as_f64)).collect();
        let ctx = context(home);
        let mut out = MissionFile { path: path.to_owned(), mission: Mission::default(), home, sources: Vec::new() };
        for (it, at) in items {
            let at = at.as_str();
            let kind = it.get("type").and_then(Value::as_str).unwrap_or("");
            if kind != "SimpleItem" {
                return Err(item_err(path, at, format!("`type` {kind:?} is not SimpleItem")));
            }
            let command = it.get("command").and_then(Value::as_u64).and_then(|c| u16::try_from(c).ok());
            let command = command.ok_or_else(|| item_err(path, at, "`command` must be a MAV_CMD number"))?;
            let frame_no = it.get("frame").and_then(Value::as_u64).and_then(|f| u8::try_from(f).ok());
            let mut frame_no = frame_no.ok_or_else(|| item_err(path, at, "`frame` must be a MAV_FRAME number"))?;
            let params = it.get("params").and_then(Value::as_array).filter(|p| p.len() == 7);
            let params = params.ok_or_else(|| item_err(path, at, "`params` must be a list of 7"))?;
            let mut p = [f64::NAN; 7];
            for (k, v) in params.iter().enumerate() {
                p[k] = match v {
                    Value::Null => f64::NAN,
                    v => v.as_f64().ok_or_else(|| item_err(path, at, format!("params[{k}] is not a number")))?,
                };
            }
            if frame_no == FRAME_TERRAIN_ALT {
                if let Some(amsl) = it.get("AMSLAltAboveTerrain").and_then(Value::as_f64) {
                    frame_no = frame::GLOBAL;
                    p[6] = amsl;
                }
            }
            if command == cmd::DO_JUMP {
                let target = jump_ids.iter().enumerate().position(|(k, id)| id.unwrap_or((k + 1) as f64) == p[0]);
                let target =
                    target.ok_or_else(|| item_err(path, at, format!("DO_JUMP to doJumpId {} which no item has", p[0])))?;
                p[0] = (target + 1) as f64;
            }
            let raw = RawItem { command, frame: frame_no, params: p };
            let c = item::from_raw(&raw, &ctx).map_err(|e| item_err(path, at, e))?;
            out.mission.items.push(c);
            out.sources.push(at.to_owned());
        }
        Ok(out)
    }

    /// Parses a `QGC WPL 110` text file.
    pub fn from_wpl_str(text: &str, path: &str) -> Result<Self, MissionFileError> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let header = lines.next().map(|(_, l)| l.trim()).unwrap_or("");
        let version = header.strip_prefix("QGC WPL").map(str::trim);
        if !matches!(version, Some("110" | "120")) {
            return Err(format_err(path, format!("first line {header:?} is not `QGC WPL 110`")));
        }
        let mut rows: Vec<(String, [f64; 12])> = Vec::new();
        for (n, line) in lines {
            let at = format!("line {}", n + 1);
            let fields: Vec<&str> = line.split_whitespace().collect();
            if fields.len() != 12 {
                return Err(item_err(path, &at, format!("{} fields, 12 expected", fields.len())));
            }
            let mut v = [0.0; 12];
            for (k, f) in fields.iter().enumerate() {
                v[k] = f.parse().map_err(|_| item_err(path, &at, format!("field {} {f:?} is not a number", k + 1)))?;
            }
            if v[0] != rows.len() as f64 {
                return Err(item_err(path, &at, format!("index {} where {} was expected (no gaps)", v[0], rows.len())));
            }
            if rows.len() > MAX_ITEMS {
                return Err(format_err(path, format!("more than {MAX_ITEMS} items")));
            }
            rows.push((at, v));
        }
        let whole_u = |x: f64, max: f64| (x.fract() == 0.0 && (0.0..=max).contains(&x)).then_some(x);
        let mut home = None;
        let mut out = MissionFile { path: path.to_owned(), mission: Mission::default(), home: None, sources: Vec::new() };
        for (i, (at, v)) in rows.iter().enumerate() {
            let command = whole_u(v[3], 65535.0).ok_or_else(|| item_err(path, at, "command is not a MAV_CMD number"))? as u16;
            let frame_no = whole_u(v[2], 255.0).ok_or_else(|| item_err(path, at, "frame is not a MAV_FRAME number"))? as u8;
            if i == 0 && command == cmd::NAV_WAYPOINT {
                let planned = PlannedHome { lat_deg: v[8], lon_deg: v[9], altitude_m: v[10] };
                planned.validate().map_err(|reason| item_err(path, at, reason))?;
                home = Some(planned);
                continue;
            }
            let raw = RawItem { command, frame: frame_no, params: [v[4], v[5], v[6], v[7], v[8], v[9], v[10]] };
            // Without a home line, item numbers still count from 1 (line 0 is an item
            // then, numbered 0, and cannot be a jump target).
            let ctx = context(home);
            let c = item::from_raw(&raw, &ctx).map_err(|e| item_err(path, at, e))?;
            out.mission.items.push(c);
            out.sources.push(at.clone());
        }
        out.home = home;
        Ok(out)
    }

    /// Checks the mission against `limits`; an error names the file and the item's line.
    pub fn check(&self, limits: &MissionLimits) -> Result<(), MissionFileError> {
        self.mission.validate(limits).map_err(|e| {
            let at = e.item().and_then(|i| self.sources.get(i)).cloned().unwrap_or_else(|| "mission".to_owned());
            item_err(&self.path, &at, e)
        })
    }

    /// Altitude of the first item that has one (m AMSL), else the home's.
    pub fn first_altitude_m(&self) -> Option<f64> {
        use crate::mission::MissionCommand as C;
        self.mission
            .items
            .iter()
            .find_map(|c| match *c {
                C::Waypoint { altitude_m, .. }
                | C::LoiterUnlimited { altitude_m, .. }
                | C::LoiterTime { altitude_m, .. }
                | C::LoiterTurns { altitude_m, .. }
                | C::ChangeAltitude { altitude_m } => Some(altitude_m),
                _ => None,
            })
            .or(self.home.map(|h| h.altitude_m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::MissionCommand;

    const LIMITS: MissionLimits =
        MissionLimits { altitude_min_m: 500.0, altitude_max_m: 8000.0, airspeed_min_mps: 25.0, airspeed_max_mps: 60.0 };

    fn example(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name)
    }

    #[test]
    fn example_files_hold_the_same_circuit() {
        let plan = MissionFile::from_file(&example("rectangle.plan")).expect("plan");
        let wpl = MissionFile::from_file(&example("rectangle.waypoints")).expect("wpl");
        assert_eq!(plan.mission, wpl.mission);
        plan.check(&LIMITS).expect("in the envelope");
        let home = plan.home.expect("home");
        assert!((home.lat_deg - 47.397742).abs() < 1e-9 && (home.lon_deg - 8.545594).abs() < 1e-9);
        let items = &plan.mission.items;
        assert!(items.iter().any(|c| matches!(c, MissionCommand::SetMorph { .. })));
        assert!(items.iter().any(|c| matches!(c, MissionCommand::ChangeSpeed { .. })));
        assert!(items.iter().any(|c| matches!(c, MissionCommand::Jump { target: 0, .. })));
        assert_eq!(plan.first_altitude_m(), Some(5000.0));
    }

    #[test]
    fn errors_name_file_line_and_reason() {
        let wpl = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.39\t8.54\t488\t1\n1\t0\t3\t16\t0\t50\t0\t0\t47.40\t8.55\t4512\t1\n3\t0\t3\t16\t0\t50\t0\t0\t47.40\t8.55\t4512\t1\n";
        let e = MissionFile::from_wpl_str(wpl, "bad.waypoints").unwrap_err().to_string();
        assert!(e.contains("bad.waypoints") && e.contains("line 4") && e.contains("index 3"), "{e}");
        // NAV_VTOL_LAND: this aircraft has no VTOL.
        let vtol = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.39\t8.54\t488\t1\n1\t0\t3\t85\t0\t0\t0\t0\t47.40\t8.55\t0\t1\n";
        let e = MissionFile::from_wpl_str(vtol, "vtol.txt").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("command 85 is not supported"), "{e}");
        let high = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.39\t8.54\t488\t1\n1\t0\t0\t16\t0\t50\t0\t0\t47.40\t8.55\t9000\t1\n";
        let f = MissionFile::from_wpl_str(high, "high.txt").expect("parses");
        let e = f.check(&LIMITS).unwrap_err().to_string();
        assert!(e.contains("high.txt, line 3") && e.contains("altitude 9000"), "{e}");
        let complex = r#"{"fileType":"Plan","mission":{"items":[{"type":"ComplexItem","complexItemType":"survey"}],"plannedHomePosition":[47.39,8.54,488]}}"#;
        let e = MissionFile::from_plan_str(complex, "s.plan").unwrap_err().to_string();
        assert!(e.contains("s.plan, mission.items[0]") && e.contains("survey"), "{e}");
        let e = MissionFile::from_plan_str("{}", "x.plan").unwrap_err().to_string();
        assert!(e.contains("fileType"), "{e}");
    }
}
