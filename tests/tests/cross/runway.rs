//! The runway's edges, judged on every flight: a takeoff that has not lifted off by
//! the runway's end, a touchdown off the runway or misaligned with it, each fails
//! by its criterion's name; a takeoff and landing on the runway passes them all.

use autopilot::control::ControllerKind;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::summary::{summary, ControllerSummary, GroundContact};
use sim::Aircraft;

const RUNWAY_CRITERIA: [&str; 4] = ["lifts_off_within_runway", "no_runway_excursion", "touchdown_on_runway", "touchdown_aligned"];

fn example(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples").join(name);
    std::fs::read_to_string(path).unwrap()
}

fn fly(text: &str, name: &str) -> ControllerSummary {
    let sc = missions::Scenario::from_toml_str(text, name).unwrap();
    let rec = FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    summary(&sc, std::slice::from_ref(&rec)).controllers["mpc"].clone()
}

fn verdict<'a>(c: &'a ControllerSummary, name: &str) -> &'a morphsim::summary::CriterionResult {
    c.criteria.iter().find(|r| r.name == name).unwrap_or_else(|| panic!("no criterion {name}: {:?}", c.criteria))
}

/// `takeoff.toml` moved to a 2500 m field, on a standard day or ISA+30, on a
/// runway of `length_m`, its first 40 s (its `[[pass]]` tables, for the whole
/// flight, dropped: the always-on criteria judge it).
fn high_field(isa_offset_c: f64, length_m: f64) -> String {
    let shift = 2500.0 - 488.0;
    let whole = example("takeoff.toml");
    let (flight, _) = whole.split_once("[[pass]]").expect("the example has pass criteria");
    let mut text = flight.replace("47.397742,8.545594,488,0", "47.397742,8.545594,2500,0");
    for h in [588.0, 538.0, 600.0] {
        text = text.replace(&format!("altitude_m = {h:.1}"), &format!("altitude_m = {:.1}", h + shift));
    }
    assert!(text.contains("2500,0") && !text.contains("altitude_m = 588.0"), "{text}");
    text.replace("duration_s = 240.0", "duration_s = 40.0")
        + &format!("\n[atmosphere]\nisa_offset_c = {isa_offset_c}\n\n[runway]\nlength_m = {length_m}\n")
}

fn roll_m(c: &ControllerSummary) -> Option<f64> {
    c.ground_contacts.iter().find_map(|g| match g {
        GroundContact::Liftoff { ground_roll_m, .. } => Some(*ground_roll_m),
        _ => None,
    })
}

/// A runway between the standard day's roll and the hot day's: the standard day
/// lifts off within it and passes; the hot day (ISA+30) is still on the wheels at
/// its end and fails `lifts_off_within_runway`, saying so.
#[test]
fn a_hot_day_at_a_high_field_runs_off_a_short_runway_by_name() {
    let long = fly(&high_field(0.0, 1000.0), "isa.toml");
    let roll_isa = roll_m(&long).expect("lifts off on a long runway");
    let hot_long = fly(&high_field(30.0, 1000.0), "hot.toml");
    let roll_hot = roll_m(&hot_long).expect("lifts off on a long runway");
    assert!(roll_hot > roll_isa * 1.05, "ISA {roll_isa:.0} m, ISA+30 {roll_hot:.0} m");
    let length_m = (0.5 * (roll_isa + roll_hot)).round();
    let isa = fly(&high_field(0.0, length_m), "isa-short.toml");
    assert!(isa.passed, "ISA on {length_m} m: {:?}", isa.criteria);
    let hot = fly(&high_field(30.0, length_m), "hot-short.toml");
    let failed = verdict(&hot, "lifts_off_within_runway");
    println!("rolls ISA {roll_isa:.0} m, ISA+30 {roll_hot:.0} m; runway {length_m} m: {}", failed.detail);
    assert!(!hot.passed && !failed.passed, "{:?}", hot.criteria);
    assert!(
        failed.detail.contains("takeoff beyond the runway's end") && failed.detail.contains("RUNWAY END"),
        "{}",
        failed.detail
    );
    assert!(hot.statustext.notices.iter().any(|n| n.text.starts_with("RUNWAY END")), "{:?}", hot.statustext);
}

/// The circuit from the runway: a liftoff and a touchdown, both on the runway,
/// aligned; every runway criterion passes on a flight that met the runway twice.
#[test]
fn a_takeoff_and_landing_on_the_runway_passes_the_runway_criteria() {
    let c = fly(&example("circuit-land.toml"), "circuit-land.toml");
    assert!(c.passed, "{:?}", c.criteria);
    let kinds: Vec<&str> = c
        .ground_contacts
        .iter()
        .map(|g| match g {
            GroundContact::Liftoff { .. } => "liftoff",
            GroundContact::Touchdown { .. } => "touchdown",
        })
        .collect();
    assert_eq!(kinds, ["liftoff", "touchdown"], "{:?}", c.ground_contacts);
    for name in RUNWAY_CRITERIA {
        assert!(verdict(&c, name).passed, "{name}: {}", verdict(&c, name).detail);
    }
    let Some(GroundContact::Touchdown {
        runway_along_m: Some(along),
        runway_cross_m: Some(cross),
        heading_error_deg: Some(error),
        ..
    }) = c.ground_contacts.last().cloned()
    else {
        panic!("a touchdown placed on the runway: {:?}", c.ground_contacts)
    };
    println!("{}; {}", verdict(&c, "touchdown_on_runway").detail, verdict(&c, "touchdown_aligned").detail);
    // The landing aims 300 m along the runway, on its centreline, flying its heading.
    assert!((0.0..1000.0).contains(&along) && cross.abs() < 5.0 && error < 2.0, "{along} {cross} {error}");
    assert!(
        verdict(&c, "touchdown_on_runway").detail.starts_with("1 touchdown(s), at most"),
        "{}",
        verdict(&c, "touchdown_on_runway").detail
    );
}

/// The circuit's final approach and touchdown point moved 60 m east, parallel to the
/// runway: the aircraft lands aligned, but beside the 30 m wide runway.
#[test]
fn an_off_centre_touchdown_fails_touchdown_on_runway() {
    let text = example("circuit-land.toml");
    let east = 60.0 / (111_320.0 * 47.3977f64.to_radians().cos());
    let lon = format!("{:.6}", 8.545594 + east);
    let moved = text
        .replace("lat_deg = 47.383351\nlon_deg = 8.545594", &format!("lat_deg = 47.383351\nlon_deg = {lon}"))
        .replace("lat_deg = 47.400440\nlon_deg = 8.545594", &format!("lat_deg = 47.400440\nlon_deg = {lon}"));
    assert_eq!(moved.matches(&lon).count(), 2, "{moved}");
    let c = fly(&moved, "circuit-off-centre.toml");
    let off = verdict(&c, "touchdown_on_runway");
    println!("{}; aligned: {}", off.detail, verdict(&c, "touchdown_aligned").detail);
    assert!(!c.passed && !off.passed, "{:?}", c.criteria);
    assert!(off.detail.contains("TOUCHDOWN OFF RUNWAY"), "{}", off.detail);
    assert!(verdict(&c, "touchdown_aligned").passed, "a parallel approach lands aligned");
}

/// The final approach flown from 400 m west of the runway's axis to the
/// touchdown point on it: the aircraft meets the runway crossing it at an angle,
/// and `touchdown_aligned` fails with the angle.
#[test]
fn a_touchdown_across_the_runway_fails_touchdown_aligned() {
    let text = example("circuit-land.toml");
    let west = 400.0 / (111_320.0 * 47.3977f64.to_radians().cos());
    let base = "lat_deg = 47.383351\nlon_deg = 8.545594";
    assert!(text.contains(base));
    let moved = text.replace(base, &format!("lat_deg = 47.391000\nlon_deg = {:.6}", 8.545594 - west));
    let c = fly(&moved, "circuit-angled.toml");
    let angled = verdict(&c, "touchdown_aligned");
    println!("{}", angled.detail);
    assert!(!c.passed && !angled.passed, "{:?}", c.criteria);
    assert!(angled.detail.contains("TOUCHDOWN MISALIGNED"), "{}", angled.detail);
}
