//! Controller and setpoint settings from the parameter table.

use super::*;
use crate::control::{altitude_limits_m, OffsetFreeSettings};
use crate::vehicle::SetpointLimits;

pub(super) fn param(params: &ParamTable, name: &'static str) -> Result<f64, AutopilotError> {
    params.get(name).ok_or(AutopilotError::MissingParam(name))
}

/// `THR_MIN` as flown, %: ArduPlane takes -100..100, its negative values asking for
/// reverse thrust, which the propeller does not give, so they fly as 0.
pub(super) fn flown_thr_min_pct(stored_pct: f64) -> f64 {
    stored_pct.max(0.0)
}

/// Controller settings from the `CTRL_*` parameters on top of the defaults, with the
/// altitude state limits following the aircraft's altitude envelope (the paper's
/// 0..5005 m box is for its single trim point, not for a vehicle that climbs from its
/// airfield) and the alpha limit
/// `CTRL_STALL_MRG` below the stall angle (`CTRL_LIMITS` = 1: the paper's box;
/// `STALL_PREVENTION` = 0: no stall-derived bound, the fits' 12 deg).
pub(super) fn controller_settings(
    params: &ParamTable,
    envelope: &AltitudeEnvelope,
) -> Result<ControllerSettings, AutopilotError> {
    let mut s = ControllerSettings {
        sample_time_s: param(params, names::CTRL_TS)?,
        horizon: param(params, names::CTRL_HORIZON)? as usize,
        state_weight: [
            param(params, names::CTRL_Q_V)?,
            param(params, names::CTRL_Q_ALPHA)?,
            param(params, names::CTRL_Q_THETA)?,
            param(params, names::CTRL_Q_Q)?,
            param(params, names::CTRL_Q_H)?,
        ],
        input_weight: [param(params, names::CTRL_R_ELEV)?, param(params, names::CTRL_R_THR)?],
        delta: param(params, names::RMPC_DELTA)?,
        state_limits: if param(params, names::CTRL_LIMITS)? == 1.0 {
            StateLimits::Paper
        } else if param(params, names::STALL_PREVENTION)? == 0.0 {
            StateLimits::Unprotected
        } else {
            StateLimits::Aircraft
        },
        stall_margin_deg: param(params, names::CTRL_STALL_MRG)?,
        offset_free: OffsetFreeSettings {
            enabled: param(params, names::CTRL_OFFSET_FREE)? == 1.0,
            ..OffsetFreeSettings::default()
        },
        ..ControllerSettings::default()
    };
    s.limits.altitude_m = altitude_limits_m(envelope);
    s.limits.airspeed_mps[1] = s.limits.airspeed_mps[1].max(param(params, names::AIRSPEED_MAX)? + 5.0);
    // ArduPlane's THR_MIN/THR_MAX bound the throttle of every automatic mode.
    let (thr_min_pct, thr_max_pct) = (flown_thr_min_pct(param(params, names::THR_MIN)?), param(params, names::THR_MAX)?);
    if thr_min_pct >= thr_max_pct {
        return Err(AutopilotError::ThrottleLimits { min_pct: thr_min_pct, max_pct: thr_max_pct });
    }
    s.limits.throttle_pct = [thr_min_pct, thr_max_pct];
    s.validate()?;
    Ok(s)
}

/// The altitudes targets may have, m AMSL: from the home field (the terrain, level
/// here; never below the atmosphere model's floor) to the aircraft's absolute ceiling.
pub(super) fn altitude_range_m(envelope: &AltitudeEnvelope, home: &Home) -> [f64; 2] {
    [envelope.floor_m.max(home.altitude_amsl_m), envelope.ceiling_m]
}

/// Setpoint settings from the parameters, altitude targets within `altitude_range_m`
/// (m AMSL: [`altitude_range_m`]).
pub(super) fn setpoint_settings(params: &ParamTable, altitude_range_m: [f64; 2]) -> Result<SetpointSettings, AutopilotError> {
    let s = SetpointSettings {
        altitude_min_m: altitude_range_m[0],
        altitude_max_m: altitude_range_m[1],
        airspeed_min_mps: param(params, names::AIRSPEED_MIN)?,
        airspeed_max_mps: param(params, names::AIRSPEED_MAX)?,
        stall_margin: param(params, names::STALL_MARGIN)?,
        climb_rate_max_mps: param(params, names::TECS_CLMB_MAX)?,
        descent_rate_max_mps: param(params, names::TECS_SINK_MAX)?,
        acceleration_max_mps2: param(params, names::ARSPD_RATE_MAX)?,
        ..SetpointSettings::default()
    };
    s.validate()?;
    Ok(s)
}

impl Autopilot {
    /// The aircraft's altitude envelope: the atmosphere model's floor to the absolute ceiling.
    pub fn altitude_envelope(&self) -> AltitudeEnvelope {
        self.envelope
    }

    /// The altitudes targets may have at the present home, m AMSL ([`altitude_range_m`]).
    pub fn altitude_range_m(&self) -> [f64; 2] {
        altitude_range_m(&self.envelope, &self.home)
    }

    /// The setpoint limits: the parameters' airspeeds, [`Autopilot::altitude_range_m`].
    pub(super) fn setpoint_limits(&self) -> SetpointLimits {
        self.params.setpoint_limits(self.altitude_range_m())
    }
}
