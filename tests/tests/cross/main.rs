//! The cross-crate tests as one test binary: each module was a binary of its
//! own, and linking some thirty copies of the whole stack was most of CI's
//! build. `cargo test -p morphsim-tests NAME` still runs one module's tests.

mod common;

mod attacks_bridge;
mod bad_input;
mod battery_failsafe;
mod bridge_loopback;
mod bridge_signing;
mod crosswind_landing;
mod elevator_stuck;
mod engine_out_glide;
mod envelope_scenarios;
mod faults;
mod fuzz_datagrams;
mod ground_start;
mod headless_record;
mod hostile_peers;
mod hot_day;
mod imu_telemetry;
mod landing;
mod manual_flying;
mod mission_scenarios;
mod mission_vehicle;
mod morph_scenarios;
mod morph_schedule;
mod paper_scenarios;
mod propeller;
mod rebuild_acks;
mod robust_scenarios;
mod runway;
mod same_loop;
mod throttle_loss;
mod tube_envelope;
mod turbulence_margin;
mod vehicle;
