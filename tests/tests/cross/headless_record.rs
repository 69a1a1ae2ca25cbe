//! A headless flight records what the served vehicle says: every STATUSTEXT with its
//! simulated time and severity goes into summary.json and junit.xml, a mission item
//! the vehicle refuses is an event that fails its criterion by name (unless waived),
//! and a waypoint counts as reached only at its altitude.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::junit::junit_xml;
use morphsim::summary::summary;
use sim::Aircraft;

/// A waypoint at 7900 m, which the short wing cannot fly at the cruise airspeed
/// (it needs about 46 m/s there), then one back at 5000 m.
fn high_waypoint(waive: &str) -> Scenario {
    let text = format!(
        r#"
name = "high-waypoint"
duration_s = 160.0
controllers = ["mpc"]
[initial]
altitude_m = 5000.0
airspeed_mps = 40.0
xi = 0.0
[[mission_item]]
kind = "waypoint"
lat_deg = 47.4157
lon_deg = 8.545594
altitude_m = 7900.0
acceptance_radius_m = 100.0
[[mission_item]]
kind = "waypoint"
lat_deg = 47.4247
lon_deg = 8.545594
altitude_m = 5000.0
acceptance_radius_m = 100.0
[[pass]]
waypoints_reached = {{ within_m = 150.0, by_s = 160.0 }}
{waive}
"#
    );
    Scenario::from_toml_str(&text, "high-waypoint").unwrap()
}

fn criterion<'a>(s: &'a morphsim::summary::Summary, name: &str) -> &'a morphsim::summary::CriterionResult {
    s.controllers["mpc"].criteria.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no criterion {name}"))
}

#[test]
fn a_refused_waypoint_fails_its_criterion_and_its_text_is_in_the_summary_and_junit() {
    let sc = high_waypoint("");
    let aircraft = Aircraft::default_aircraft();
    let rec = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    let refused = rec.refused_items.first().expect("the 7900 m item is refused");
    assert_eq!(refused.seq, 0);
    assert!(refused.reason.contains("7900 m"), "{}", refused.reason);
    let s = summary(&sc, &[rec]);
    assert!(!s.passed);
    let reached = criterion(&s, "pass[0].waypoints_reached");
    assert!(!reached.passed, "{}", reached.detail);
    assert!(reached.detail.contains("item 0 refused"), "{}", reached.detail);
    // Reached over the ground at 5000 m is not reached at 7900 m.
    assert!(reached.detail.contains("missing [0]"), "{}", reached.detail);
    assert!(!criterion(&s, "no_refused_item").passed);

    let json = serde_json::to_value(&s).unwrap();
    let texts = json["controllers"]["mpc"]["statustext"]["notices"].as_array().unwrap();
    let said = texts.iter().find(|n| n["text"].as_str().unwrap().contains("altitude refused")).expect("the refusal is recorded");
    assert_eq!(said["severity"], "WARNING");
    assert!(said["time_s"].as_f64().unwrap() > 0.0);
    let xml = junit_xml(&s);
    assert!(xml.contains("WARNING Item 0 altitude refused"), "{xml}");
}

#[test]
fn a_waived_refusal_passes_no_refused_item_with_its_reason() {
    let sc = high_waypoint("[waive]\nno_refused_item = \"the high leg is for the long wing\"");
    let aircraft = Aircraft::default_aircraft();
    let rec = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    let s = summary(&sc, &[rec]);
    let c = criterion(&s, "no_refused_item");
    assert!(c.passed && c.detail.starts_with("waived (the high leg is for the long wing)"), "{}", c.detail);
}
