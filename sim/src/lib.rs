//! The plant of morphsim: a telescopic-wing (variable-span) aircraft's
//! longitudinal flight dynamics, after Ren, Wei and Wang, "Design of a
//! Morphing Aircraft Based on Model Predictive Control", Appl. Sci. 2025,
//! 15(8), 4380 (paper-facts.md restores its equations).
//!
//! The step is a fixed pipeline of pure functions:
//! - [`atmosphere`]: ISA, -0.5..32 km.
//! - [`aircraft`]: the aircraft file; coefficients of eq. (2), (3), (6) as polynomials in xi.
//! - [`calibration`]: how the default aircraft reproduces the paper's trim curves, eq. (9)-(10).
//! - [`poststall`]: the wing's C_L, C_D, C_m over |alpha| <= 90 deg: linear fits, stall, flat plate.
//! - [`dynamics`]: forces and x_dot = f(x, u, xi, w), eq. (5) in a banked plane, plus position and heading.
//! - [`lateral`]: bank response, coordinated turns, local tangent plane and WGS-84 positions.
//! - [`lateral_derivatives`]: lateral-directional derivatives (strip theory, fin, fuselage) and inertias against xi.
//! - [`rigid_body`]: the six-degree-of-freedom rigid body (Stevens & Lewis): sideslip, roll and yaw rates, ailerons and rudder.
//! - [`actuators`]: elevator rate and travel, throttle lag, morph actuator rate.
//! - [`disturbance`]: periodic, step and seeded random gust forces; turbulence in the air.
//! - [`air`]: moving air: wind shear, Dryden turbulence (MIL-F-8785C), the aerodynamic velocity.
//! - [`integrator`]: fixed-step RK4, allocation-free.
//! - [`propulsion`]: electric propulsion: thrust at the motor's power limit and its cost (momentum theory), the battery.
//! - [`plant`]: actuators (with injected faults), disturbance and dynamics stepped together.
//! - [`world`]: the world step: disturbances, plant, wind, ground track, and the sensors on top.
//! - [`imu`]: body rates and specific force from the motion flown (RAW_IMU, SCALED_IMU).
//! - [`sensors`]: what is measured of the truth: seeded Gaussian noise per sensor.
//! - [`stall`]: stall angle, 1 g stall speed, level-flight lift coefficient.
//! - [`events`]: typed flight events (stall, departure) from the truth state, with dwell.
//! - [`envelope`]: the airspeed range of steady flight against xi and altitude.
//! - [`runway`]: the runway's rectangle (length, width, heading from home) and the wheels judged against it.
//! - [`ground`]: wheels on a level runway: normal force, rolling and braking friction, tail strike, touchdown.
//! - [`glide`]: steady flight at a fixed throttle (a dead engine: 0), best-glide airspeed.
//! - [`gust_margin`]: the turbulence penetration airspeed for a measured gust intensity.
//! - [`trim`]: steady flight at any airspeed, altitude, xi and flight-path angle.
//! - [`linearise`]: Jacobians A, B, E by central differences.
//! - [`lpv`]: the LPV model A(xi) = A0 + A1 xi (eq. 7, 11, 12), fit residual, ZOH.
//! - [`paper`]: the paper's published curves, as calibration targets.
//!
//! SI units and radians throughout; throttle is a fraction 0..1.
//! This crate knows nothing of controllers, MAVLink or async.

pub mod actuators;
pub mod air;
pub mod aircraft;
pub mod atmosphere;
pub mod calibration;
pub mod disturbance;
pub mod dynamics;
pub mod envelope;
pub mod events;
pub mod glide;
pub mod ground;
pub mod gust_margin;
pub mod imu;
pub mod integrator;
pub mod lateral;
pub mod lateral_derivatives;
pub mod linearise;
pub mod lpv;
pub mod paper;
pub mod plant;
pub mod poly;
pub mod poststall;
pub mod propulsion;
pub mod rigid_body;
pub mod runway;
pub mod sensors;
pub mod sitl;
pub mod stall;
pub mod trim;
pub mod world;

pub use actuators::{ActuatorCommand, ActuatorFaults, Actuators, ElevatorFault};
pub use aircraft::Aircraft;
pub use dynamics::{Controls, Disturbance, State};
pub use plant::{Plant, PlantError, Validity};
pub use sensors::{SensorNoise, Sensors};
pub use trim::{trim, trim_in_turn, Trim, TrimError};
pub use world::{Runway, World, WorldError};
