//! ArduPlane's parameters for hardware morphsim does not have: serial ports, the
//! flight board, sensors' calibration and identities, logging, LEDs, relays,
//! cameras. Ground stations and scripts read (and save, and load) them; here they
//! are stored and read back with no effect ([`Counterpart::ArduPlaneStored`]).
//! Names, types and defaults are ArduPlane SITL's (its PARAM_REQUEST_LIST,
//! `tests/data/arduplane-sitl-params.txt`); the range is the type's, as ArduPilot
//! accepts any value of the type for them. A parameter that changes how
//! ArduPlane flies (sensor selection, filters, the EKF, RC and servo mapping) is
//! not here: it is modelled in the autopilot's list or absent.
//!
//! Also `SYSID_THISMAV`, which like ArduPlane's applies at the next start
//! (`serve --params`), and reads the system id served.

use autopilot::vehicle::{names, Counterpart, ParamDescriptor, ParamKind};

/// The stored parameters' descriptors, after the autopilot's and the SIM_ ones.
pub fn descriptors() -> Vec<ParamDescriptor> {
    let sysid = ParamDescriptor {
        name: names::SYSID_THISMAV,
        kind: ParamKind::Int16,
        default: 1.0,
        min: 1.0,
        max: 255.0,
        unit: "",
        description: "MAVLink system id; a write applies at the next start (serve --params), as on ArduPlane",
        counterpart: Counterpart::ArduPlane,
    };
    let stored = STORED.iter().map(|&(name, kind, default, description)| {
        let (min, max) = kind.type_range();
        ParamDescriptor { name, kind, default, min, max, unit: "", description, counterpart: Counterpart::ArduPlaneStored }
    });
    std::iter::once(sysid).chain(stored).collect()
}

/// Whether writing `name` only stores it.
pub fn is_stored(name: &str) -> bool {
    name == names::SYSID_THISMAV || STORED.iter().any(|(n, ..)| *n == name)
}

const FORMAT: &str = "Parameter storage format version";
const LOGGING: &str = "DataFlash logging configuration (morphsim logs every run whatever these say)";
const BARO: &str = "Barometer calibration and identity (SIM_BARO_RND sets the simulated noise)";
const CAMERA: &str = "Camera and mount";
const RELAY: &str = "Relay outputs";
const COMPASS: &str = "Compass calibration and identity (the simulated heading is exact)";
const IMU: &str = "Inertial sensor calibration and identity (the simulated IMU is exact)";
const BOARD: &str = "Flight-board configuration (no board: morphsim runs on the host)";
const CAN: &str = "CAN bus drivers";
const RPM: &str = "RPM sensors";
const NOTIFY: &str = "LEDs, buzzer and display";
const OTHER_TELEMETRY: &str = "Telemetry and OSD outputs other than MAVLink";
const TEMPERATURE: &str = "Temperature sensors";
const STATISTICS: &str = "Flight statistics counters";
const SERIAL: &str = "Serial port configuration (morphsim has no serial ports; its links are UDP and TCP)";

/// (name, ArduPlane's type, ArduPlane SITL's value, what it configures).
const STORED: [(&str, ParamKind, f64, &str); 237] = [
    ("FORMAT_VERSION", ParamKind::Int16, 13.0, FORMAT),
    ("LOG_BITMASK", ParamKind::Int, 65535.0, LOGGING),
    ("BARO1_GND_PRESS", ParamKind::Float, 94504.6, BARO),
    ("BARO_GND_TEMP", ParamKind::Float, 0.0, BARO),
    ("BARO_EXT_BUS", ParamKind::Int8, -1.0, BARO),
    ("BARO2_GND_PRESS", ParamKind::Float, 94505.1, BARO),
    ("BARO3_GND_PRESS", ParamKind::Float, 0.0, BARO),
    ("BARO_FLTR_RNG", ParamKind::Int8, 0.0, BARO),
    ("BARO_PROBE_EXT", ParamKind::Int, 0.0, BARO),
    ("BARO1_DEVID", ParamKind::Int, 65540.0, BARO),
    ("BARO2_DEVID", ParamKind::Int, 65796.0, BARO),
    ("BARO3_DEVID", ParamKind::Int, 0.0, BARO),
    ("BARO1_WCF_ENABLE", ParamKind::Int8, 0.0, BARO),
    ("BARO2_WCF_ENABLE", ParamKind::Int8, 0.0, BARO),
    ("BARO3_WCF_ENABLE", ParamKind::Int8, 0.0, BARO),
    ("CAM_MAX_ROLL", ParamKind::Int16, 0.0, CAMERA),
    ("CAM_AUTO_ONLY", ParamKind::Int8, 0.0, CAMERA),
    ("CAM1_TYPE", ParamKind::Int8, 0.0, CAMERA),
    ("CAM2_TYPE", ParamKind::Int8, 0.0, CAMERA),
    ("RELAY1_FUNCTION", ParamKind::Int8, 1.0, RELAY),
    ("RELAY1_PIN", ParamKind::Int16, 13.0, RELAY),
    ("RELAY1_DEFAULT", ParamKind::Int8, 0.0, RELAY),
    ("RELAY1_INVERTED", ParamKind::Int8, 0.0, RELAY),
    ("RELAY2_FUNCTION", ParamKind::Int8, 0.0, RELAY),
    ("RELAY3_FUNCTION", ParamKind::Int8, 0.0, RELAY),
    ("RELAY4_FUNCTION", ParamKind::Int8, 0.0, RELAY),
    ("RELAY5_FUNCTION", ParamKind::Int8, 0.0, RELAY),
    ("RELAY6_FUNCTION", ParamKind::Int8, 0.0, RELAY),
    ("COMPASS_OFS_X", ParamKind::Float, 5.0, COMPASS),
    ("COMPASS_OFS_Y", ParamKind::Float, 13.0, COMPASS),
    ("COMPASS_OFS_Z", ParamKind::Float, -18.0, COMPASS),
    ("COMPASS_MOTCT", ParamKind::Int8, 0.0, COMPASS),
    ("COMPASS_MOT_X", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_MOT_Y", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_MOT_Z", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_EXTERNAL", ParamKind::Int8, 1.0, COMPASS),
    ("COMPASS_OFS2_X", ParamKind::Float, 5.0, COMPASS),
    ("COMPASS_OFS2_Y", ParamKind::Float, 13.0, COMPASS),
    ("COMPASS_OFS2_Z", ParamKind::Float, -18.0, COMPASS),
    ("COMPASS_MOT2_X", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_MOT2_Y", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_MOT2_Z", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_OFS3_X", ParamKind::Float, 5.0, COMPASS),
    ("COMPASS_OFS3_Y", ParamKind::Float, 13.0, COMPASS),
    ("COMPASS_OFS3_Z", ParamKind::Float, -18.0, COMPASS),
    ("COMPASS_MOT3_X", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_MOT3_Y", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_MOT3_Z", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_DEV_ID", ParamKind::Int, 97539.0, COMPASS),
    ("COMPASS_DEV_ID2", ParamKind::Int, 131874.0, COMPASS),
    ("COMPASS_DEV_ID3", ParamKind::Int, 263178.0, COMPASS),
    ("COMPASS_EXTERN2", ParamKind::Int8, 0.0, COMPASS),
    ("COMPASS_EXTERN3", ParamKind::Int8, 0.0, COMPASS),
    ("COMPASS_DIA_X", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_DIA_Y", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_DIA_Z", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_ODI_X", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_ODI_Y", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_ODI_Z", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_DIA2_X", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_DIA2_Y", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_DIA2_Z", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_ODI2_X", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_ODI2_Y", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_ODI2_Z", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_DIA3_X", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_DIA3_Y", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_DIA3_Z", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_ODI3_X", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_ODI3_Y", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_ODI3_Z", ParamKind::Float, 0.0, COMPASS),
    ("COMPASS_CAL_FIT", ParamKind::Float, 16.0, COMPASS),
    ("COMPASS_OFFS_MAX", ParamKind::Int16, 1800.0, COMPASS),
    ("COMPASS_PMOT_EN", ParamKind::Int8, 0.0, COMPASS),
    ("COMPASS_FLTR_RNG", ParamKind::Int8, 0.0, COMPASS),
    ("COMPASS_AUTO_ROT", ParamKind::Int8, 2.0, COMPASS),
    ("COMPASS_PRIO1_ID", ParamKind::Int, 97539.0, COMPASS),
    ("COMPASS_PRIO2_ID", ParamKind::Int, 131874.0, COMPASS),
    ("COMPASS_PRIO3_ID", ParamKind::Int, 263178.0, COMPASS),
    ("COMPASS_SCALE", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_SCALE2", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_SCALE3", ParamKind::Float, 1.0, COMPASS),
    ("COMPASS_DEV_ID4", ParamKind::Int, 97283.0, COMPASS),
    ("COMPASS_DEV_ID5", ParamKind::Int, 97795.0, COMPASS),
    ("COMPASS_DEV_ID6", ParamKind::Int, 98051.0, COMPASS),
    ("COMPASS_DEV_ID7", ParamKind::Int, 0.0, COMPASS),
    ("COMPASS_DEV_ID8", ParamKind::Int, 0.0, COMPASS),
    ("INS_GYROFFS_X", ParamKind::Float, 0.0, IMU),
    ("INS_GYROFFS_Y", ParamKind::Float, 0.0, IMU),
    ("INS_GYROFFS_Z", ParamKind::Float, 0.0, IMU),
    ("INS_GYR2OFFS_X", ParamKind::Float, 0.0, IMU),
    ("INS_GYR2OFFS_Y", ParamKind::Float, 0.0, IMU),
    ("INS_GYR2OFFS_Z", ParamKind::Float, 0.0, IMU),
    ("INS_GYR3OFFS_X", ParamKind::Float, 0.0, IMU),
    ("INS_GYR3OFFS_Y", ParamKind::Float, 0.0, IMU),
    ("INS_GYR3OFFS_Z", ParamKind::Float, 0.0, IMU),
    ("INS_ACCSCAL_X", ParamKind::Float, 1.001, IMU),
    ("INS_ACCSCAL_Y", ParamKind::Float, 1.001, IMU),
    ("INS_ACCSCAL_Z", ParamKind::Float, 1.001, IMU),
    ("INS_ACCOFFS_X", ParamKind::Float, 0.001, IMU),
    ("INS_ACCOFFS_Y", ParamKind::Float, 0.001, IMU),
    ("INS_ACCOFFS_Z", ParamKind::Float, 0.001, IMU),
    ("INS_ACC2SCAL_X", ParamKind::Float, 1.001, IMU),
    ("INS_ACC2SCAL_Y", ParamKind::Float, 1.001, IMU),
    ("INS_ACC2SCAL_Z", ParamKind::Float, 1.001, IMU),
    ("INS_ACC2OFFS_X", ParamKind::Float, 0.001, IMU),
    ("INS_ACC2OFFS_Y", ParamKind::Float, 0.001, IMU),
    ("INS_ACC2OFFS_Z", ParamKind::Float, 0.001, IMU),
    ("INS_ACC3SCAL_X", ParamKind::Float, 1.0, IMU),
    ("INS_ACC3SCAL_Y", ParamKind::Float, 1.0, IMU),
    ("INS_ACC3SCAL_Z", ParamKind::Float, 1.0, IMU),
    ("INS_ACC3OFFS_X", ParamKind::Float, 0.0, IMU),
    ("INS_ACC3OFFS_Y", ParamKind::Float, 0.0, IMU),
    ("INS_ACC3OFFS_Z", ParamKind::Float, 0.0, IMU),
    ("INS_GYR_CAL", ParamKind::Int8, 0.0, IMU),
    ("INS_TRIM_OPTION", ParamKind::Int8, 1.0, IMU),
    ("INS_ACC_BODYFIX", ParamKind::Int8, 2.0, IMU),
    ("INS_POS1_X", ParamKind::Float, 0.0, IMU),
    ("INS_POS1_Y", ParamKind::Float, 0.0, IMU),
    ("INS_POS1_Z", ParamKind::Float, 0.0, IMU),
    ("INS_POS2_X", ParamKind::Float, 0.0, IMU),
    ("INS_POS2_Y", ParamKind::Float, 0.0, IMU),
    ("INS_POS2_Z", ParamKind::Float, 0.0, IMU),
    ("INS_POS3_X", ParamKind::Float, 0.0, IMU),
    ("INS_POS3_Y", ParamKind::Float, 0.0, IMU),
    ("INS_POS3_Z", ParamKind::Float, 0.0, IMU),
    ("INS_GYR_ID", ParamKind::Int, 2752770.0, IMU),
    ("INS_GYR2_ID", ParamKind::Int, 2752780.0, IMU),
    ("INS_GYR3_ID", ParamKind::Int, 0.0, IMU),
    ("INS_ACC_ID", ParamKind::Int, 2753030.0, IMU),
    ("INS_ACC2_ID", ParamKind::Int, 2753040.0, IMU),
    ("INS_ACC3_ID", ParamKind::Int, 0.0, IMU),
    ("INS_LOG_BAT_CNT", ParamKind::Int16, 1024.0, IMU),
    ("INS_LOG_BAT_MASK", ParamKind::Int8, 0.0, IMU),
    ("INS_LOG_BAT_OPT", ParamKind::Int8, 0.0, IMU),
    ("INS_LOG_BAT_LGIN", ParamKind::Int8, 20.0, IMU),
    ("INS_LOG_BAT_LGCT", ParamKind::Int16, 32.0, IMU),
    ("INS_TCAL1_ENABLE", ParamKind::Int8, 0.0, IMU),
    ("INS_TCAL2_ENABLE", ParamKind::Int8, 0.0, IMU),
    ("INS_TCAL3_ENABLE", ParamKind::Int8, 0.0, IMU),
    ("INS_ACC1_CALTEMP", ParamKind::Float, -300.0, IMU),
    ("INS_GYR1_CALTEMP", ParamKind::Float, -300.0, IMU),
    ("INS_ACC2_CALTEMP", ParamKind::Float, -300.0, IMU),
    ("INS_GYR2_CALTEMP", ParamKind::Float, -300.0, IMU),
    ("INS_ACC3_CALTEMP", ParamKind::Float, -300.0, IMU),
    ("INS_GYR3_CALTEMP", ParamKind::Float, -300.0, IMU),
    ("INS_TCAL_OPTIONS", ParamKind::Int, 0.0, IMU),
    ("INS_RAW_LOG_OPT", ParamKind::Int16, 0.0, IMU),
    ("MNT1_TYPE", ParamKind::Int8, 0.0, CAMERA),
    ("MNT2_TYPE", ParamKind::Int8, 0.0, CAMERA),
    ("BRD_SAFETY_DEFLT", ParamKind::Int8, 0.0, BOARD),
    ("BRD_SERIAL_NUM", ParamKind::Int, 0.0, BOARD),
    ("BRD_SAFETY_MASK", ParamKind::Int, 0.0, BOARD),
    ("BRD_SAFETYOPTION", ParamKind::Int16, 3.0, BOARD),
    ("BRD_RTC_TYPES", ParamKind::Int8, 1.0, BOARD),
    ("BRD_RTC_TZ_MIN", ParamKind::Int16, 0.0, BOARD),
    ("BRD_VBUS_MIN", ParamKind::Float, 4.3, BOARD),
    ("BRD_VSERVO_MIN", ParamKind::Float, 0.0, BOARD),
    ("BRD_OPTIONS", ParamKind::Int, 0.0, BOARD),
    ("BRD_BOOT_DELAY", ParamKind::Int16, 0.0, BOARD),
    ("BRD_SD_MISSION", ParamKind::Int16, 0.0, BOARD),
    ("BRD_SD_FENCE", ParamKind::Int16, 0.0, BOARD),
    ("CAN_P1_DRIVER", ParamKind::Int8, 0.0, CAN),
    ("CAN_P2_DRIVER", ParamKind::Int8, 0.0, CAN),
    ("CAN_D1_PROTOCOL", ParamKind::Int8, 1.0, CAN),
    ("CAN_D1_PROTOCOL2", ParamKind::Int8, 0.0, CAN),
    ("CAN_D2_PROTOCOL", ParamKind::Int8, 1.0, CAN),
    ("CAN_D2_PROTOCOL2", ParamKind::Int8, 0.0, CAN),
    ("CAN_LOGLEVEL", ParamKind::Int8, 0.0, CAN),
    ("RPM1_TYPE", ParamKind::Int8, 0.0, RPM),
    ("RPM2_TYPE", ParamKind::Int8, 0.0, RPM),
    ("NTF_LED_BRIGHT", ParamKind::Int8, 3.0, NOTIFY),
    ("NTF_BUZZ_TYPES", ParamKind::Int8, 5.0, NOTIFY),
    ("NTF_LED_OVERRIDE", ParamKind::Int8, 0.0, NOTIFY),
    ("NTF_DISPLAY_TYPE", ParamKind::Int8, 0.0, NOTIFY),
    ("NTF_BUZZ_PIN", ParamKind::Int8, -1.0, NOTIFY),
    ("NTF_LED_TYPES", ParamKind::Int, 123079.0, NOTIFY),
    ("NTF_BUZZ_ON_LVL", ParamKind::Int8, 1.0, NOTIFY),
    ("NTF_BUZZ_VOLUME", ParamKind::Int8, 100.0, NOTIFY),
    ("NTF_LED_LEN", ParamKind::Int8, 1.0, NOTIFY),
    ("VTX_ENABLE", ParamKind::Int8, 0.0, OTHER_TELEMETRY),
    ("MSP_OSD_NCELLS", ParamKind::Int8, 0.0, OTHER_TELEMETRY),
    ("MSP_OPTIONS", ParamKind::Int8, 0.0, OTHER_TELEMETRY),
    ("FRSKY_UPLINK_ID", ParamKind::Int8, 13.0, OTHER_TELEMETRY),
    ("FRSKY_DNLINK1_ID", ParamKind::Int8, 20.0, OTHER_TELEMETRY),
    ("FRSKY_DNLINK2_ID", ParamKind::Int8, 7.0, OTHER_TELEMETRY),
    ("FRSKY_DNLINK_ID", ParamKind::Int8, 27.0, OTHER_TELEMETRY),
    ("FRSKY_OPTIONS", ParamKind::Int8, 0.0, OTHER_TELEMETRY),
    ("TEMP_LOG", ParamKind::Int8, 0.0, TEMPERATURE),
    ("TEMP1_TYPE", ParamKind::Int8, 0.0, TEMPERATURE),
    ("TEMP2_TYPE", ParamKind::Int8, 0.0, TEMPERATURE),
    ("TEMP3_TYPE", ParamKind::Int8, 0.0, TEMPERATURE),
    ("NMEA_RATE_MS", ParamKind::Int16, 100.0, OTHER_TELEMETRY),
    ("NMEA_MSG_EN", ParamKind::Int16, 3.0, OTHER_TELEMETRY),
    ("STAT_BOOTCNT", ParamKind::Int16, 1.0, STATISTICS),
    ("STAT_FLTTIME", ParamKind::Int, 0.0, STATISTICS),
    ("STAT_RUNTIME", ParamKind::Int, 0.0, STATISTICS),
    ("STAT_RESET", ParamKind::Int, 1.0, STATISTICS),
    ("LOG_BACKEND_TYPE", ParamKind::Int8, 1.0, LOGGING),
    ("LOG_FILE_BUFSIZE", ParamKind::Int16, 200.0, LOGGING),
    ("LOG_DISARMED", ParamKind::Int8, 0.0, LOGGING),
    ("LOG_REPLAY", ParamKind::Int8, 0.0, LOGGING),
    ("LOG_FILE_DSRMROT", ParamKind::Int8, 0.0, LOGGING),
    ("LOG_MAV_BUFSIZE", ParamKind::Int8, 8.0, LOGGING),
    ("LOG_FILE_TIMEOUT", ParamKind::Int16, 5.0, LOGGING),
    ("LOG_FILE_MB_FREE", ParamKind::Int16, 500.0, LOGGING),
    ("LOG_FILE_RATEMAX", ParamKind::Float, 0.0, LOGGING),
    ("LOG_MAV_RATEMAX", ParamKind::Float, 0.0, LOGGING),
    ("LOG_BLK_RATEMAX", ParamKind::Float, 0.0, LOGGING),
    ("LOG_DARM_RATEMAX", ParamKind::Float, 0.0, LOGGING),
    ("LOG_MAX_FILES", ParamKind::Int16, 500.0, LOGGING),
    ("SERIAL0_BAUD", ParamKind::Int, 115.0, SERIAL),
    ("SERIAL0_PROTOCOL", ParamKind::Int8, 2.0, SERIAL),
    ("SERIAL1_PROTOCOL", ParamKind::Int8, 2.0, SERIAL),
    ("SERIAL1_BAUD", ParamKind::Int, 57.0, SERIAL),
    ("SERIAL2_PROTOCOL", ParamKind::Int8, 2.0, SERIAL),
    ("SERIAL2_BAUD", ParamKind::Int, 57.0, SERIAL),
    ("SERIAL3_PROTOCOL", ParamKind::Int8, 5.0, SERIAL),
    ("SERIAL3_BAUD", ParamKind::Int, 230.0, SERIAL),
    ("SERIAL4_PROTOCOL", ParamKind::Int8, 5.0, SERIAL),
    ("SERIAL4_BAUD", ParamKind::Int, 230.0, SERIAL),
    ("SERIAL5_PROTOCOL", ParamKind::Int8, -1.0, SERIAL),
    ("SERIAL5_BAUD", ParamKind::Int, 57.0, SERIAL),
    ("SERIAL6_PROTOCOL", ParamKind::Int8, -1.0, SERIAL),
    ("SERIAL6_BAUD", ParamKind::Int, 57.0, SERIAL),
    ("SERIAL1_OPTIONS", ParamKind::Int, 0.0, SERIAL),
    ("SERIAL2_OPTIONS", ParamKind::Int, 0.0, SERIAL),
    ("SERIAL3_OPTIONS", ParamKind::Int, 0.0, SERIAL),
    ("SERIAL4_OPTIONS", ParamKind::Int, 0.0, SERIAL),
    ("SERIAL5_OPTIONS", ParamKind::Int, 0.0, SERIAL),
    ("SERIAL6_OPTIONS", ParamKind::Int, 0.0, SERIAL),
    ("SERIAL_PASS1", ParamKind::Int8, 0.0, SERIAL),
    ("SERIAL_PASS2", ParamKind::Int8, -1.0, SERIAL),
    ("SERIAL_PASSTIMO", ParamKind::Int8, 15.0, SERIAL),
    ("SERIAL7_PROTOCOL", ParamKind::Int8, -1.0, SERIAL),
    ("SERIAL7_BAUD", ParamKind::Int, 57.0, SERIAL),
    ("SERIAL7_OPTIONS", ParamKind::Int, 0.0, SERIAL),
];

#[cfg(test)]
mod tests {
    use super::*;
    use autopilot::vehicle::ParamTable;

    /// ArduPlane SITL's list: name, value, MAV_PARAM_TYPE.
    fn sitl() -> Vec<(&'static str, f64, ParamKind)> {
        include_str!("../../tests/data/arduplane-sitl-params.txt")
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                let kind = match f[2] {
                    "2" => ParamKind::Int8,
                    "4" => ParamKind::Int16,
                    "6" => ParamKind::Int,
                    "9" => ParamKind::Float,
                    other => panic!("{l}: type {other}"),
                };
                (f[0], f[1].parse().expect("a number"), kind)
            })
            .collect()
    }

    /// The SITL list's name for ArduPlane 4.5's (4.7 renamed the MAVLink ids).
    fn sitl_name(name: &str) -> &str {
        match name {
            "SYSID_THISMAV" => "MAV_SYSID",
            "SYSID_MYGCS" => "MAV_GCS_SYSID",
            // 4.7's MAV_OPTIONS bit 0.
            "SYSID_ENFORCE" => "MAV_OPTIONS",
            other => other,
        }
    }

    #[test]
    fn every_arduplane_parameter_has_arduplanes_type_and_the_stored_ones_its_sitl_value() {
        let sitl = sitl();
        let table = crate::sim_params::vehicle_table(&ParamTable::with_defaults());
        let mut checked = 0;
        for (d, value) in table.iter() {
            if matches!(d.counterpart, Counterpart::MorphsimOnly | Counterpart::Sitl | Counterpart::SitlDiffers) {
                continue;
            }
            let Some(&(_, sitl_value, sitl_kind)) = sitl.iter().find(|(n, ..)| *n == sitl_name(d.name)) else {
                panic!("{} is not one of ArduPlane's parameters", d.name);
            };
            assert_eq!(d.kind, sitl_kind, "{}: type", d.name);
            if d.counterpart == Counterpart::ArduPlaneStored {
                assert_eq!(value, sitl_value, "{}: SITL's value", d.name);
                assert!(is_stored(d.name), "{}", d.name);
            }
            checked += 1;
        }
        assert!(checked > 200, "{checked}");
    }

    #[test]
    fn the_scripts_parameters_are_there() {
        let table = crate::sim_params::vehicle_table(&ParamTable::with_defaults());
        for name in ["THR_MIN", "THR_MAX", "SYSID_THISMAV", "PTCH_LIM_MAX_DEG", "SERIAL0_BAUD", "INS_ACCOFFS_X", "LOG_BITMASK"] {
            assert!(table.index_of(name).is_some(), "{name}");
        }
    }
}
