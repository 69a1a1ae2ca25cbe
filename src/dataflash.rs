//! ArduPilot DataFlash logs (`.BIN`): every served and headless flight writes one,
//! which pymavlink's `DFReader`, `mavlogdump.py`, MAVExplorer and UAV Log Viewer
//! read, and which `serve` lists and sends over MAVLink (LOG_REQUEST_LIST/DATA).
//!
//! The format is ArduPilot's: each message is `0xA3 0x95`, a type byte and its
//! fields, little-endian; the FMT messages (type 128) at the start describe every
//! other type (name, length, field types, column names), so readers need no schema.
//! The messages and columns carry ArduPlane's names where the quantity is the same
//! (ATT, CTUN, NTUN, GPS, BAT, MODE, MSG, CMD, PARM), in its units (degrees, m,
//! m/s, %, V, A, mAh, Wh); MRPH is morphsim's own: the wing and the controller.
//!
//! The vehicle loop only samples ([`FlightLog::step`] and the rest): a record is
//! plain data sent over a bounded channel to a writer thread, which encodes and
//! writes it. A full channel drops the record and counts it ([`LogSummary::dropped`]);
//! the loop never waits on the disk and allocates nothing per tick.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;

use autopilot::vehicle::{FlightMode, Home, ParamTable, VehicleTelemetry};
use missions::Mission;

use crate::flight::Sample;
use crate::record::SampleSink;

/// Samples per second of simulation time of the flight messages (ATT, CTUN, NTUN,
/// GPS, MRPH); BAT once a second. ArduPlane logs ATT at its loop rate; 10 Hz keeps a
/// long flight small enough to fetch over MAVLink.
pub const SAMPLE_HZ: f64 = 10.0;
/// Records the channel holds before the loop's next ones are dropped.
const CHANNEL_RECORDS: usize = 8192;
/// ArduPilot's message header.
const HEAD: [u8; 2] = [0xA3, 0x95];
const FMT_TYPE: u8 = 128;
/// Longest MSG text (ArduPilot's `Z`: 64 bytes).
const TEXT_MAX: usize = 64;

/// Why a log could not be written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("DataFlash log {path}: {source}")]
    Io { path: PathBuf, source: io::Error },
    #[error("DataFlash log {path}: the writer thread panicked")]
    Writer { path: PathBuf },
}

/// What a finished log holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogSummary {
    pub path: PathBuf,
    /// Records written.
    pub written: u64,
    /// Records the loop dropped because the writer had fallen behind.
    pub dropped: u64,
}

/// One message's fields, plain data so that sending it allocates nothing.
#[derive(Debug, Clone, Copy)]
enum Record {
    Parm { t_us: u64, name: [u8; 16], value: f32 },
    Msg { t_us: u64, text: [u8; TEXT_MAX] },
    Mode { t_us: u64, mode: u8 },
    Cmd { t_us: u64, total: u16, num: u16, id: u16, p: [f32; 4], lat_e7: i32, lon_e7: i32, alt_m: f32, frame: u8 },
    Flight { t_us: u64, t: Row },
    Bat { t_us: u64, volt: f32, curr: f32, used_mah: f32, used_wh: f32, rem_pct: u8 },
}

/// What the flight messages hold at one instant (NaN: not known to this flight).
#[derive(Debug, Clone, Copy)]
struct Row {
    nav_roll_deg: f32,
    roll_deg: f32,
    pitch_deg: f32,
    yaw_deg: f32,
    throttle_pct: f32,
    airspeed_mps: f32,
    wp_dist_m: f32,
    target_bearing_deg: f32,
    xtrack_m: f32,
    altitude_error_m: f32,
    airspeed_error_mps: f32,
    target_alt_m: f32,
    target_airspeed_mps: f32,
    lat_e7: i32,
    lon_e7: i32,
    alt_m: f32,
    groundspeed_mps: f32,
    course_deg: f32,
    climb_mps: f32,
    xi: f32,
    xi_cmd: f32,
    controller: u8,
    solve_us: f32,
    ctrl_load: f32,
    ctrl_fails: u32,
}

/// The message types: id, name, field types (ArduPilot's format letters) and columns.
const FORMATS: [(u8, &str, &str, &str); 10] = [
    (129, "PARM", "QNf", "TimeUS,Name,Value"),
    (130, "MSG", "QZ", "TimeUS,Message"),
    (131, "MODE", "QMBB", "TimeUS,Mode,ModeNum,Rsn"),
    (132, "CMD", "QHHHffffLLfB", "TimeUS,CTot,CNum,CId,Prm1,Prm2,Prm3,Prm4,Lat,Lng,Alt,Frame"),
    (133, "ATT", "Qffff", "TimeUS,DesRoll,Roll,Pitch,Yaw"),
    (134, "CTUN", "Qfffff", "TimeUS,NavRoll,Roll,Pitch,ThO,As"),
    (135, "NTUN", "Qfffffff", "TimeUS,Dist,TBrg,XT,AltE,AspdE,TAlt,TAspd"),
    (136, "GPS", "QBBIHBfLLffff", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ"),
    (137, "BAT", "QBffffB", "TimeUS,Inst,Volt,Curr,CurrTot,EnrgTot,RemPct"),
    (138, "MRPH", "QffBffI", "TimeUS,Xi,XiCmd,Ctrl,SolveUs,Load,Fails"),
];

/// Bytes of one field of format letter `c`.
fn field_len(c: u8) -> usize {
    match c {
        b'b' | b'B' | b'M' => 1,
        b'h' | b'H' | b'c' | b'C' => 2,
        b'i' | b'I' | b'f' | b'L' | b'e' | b'E' | b'n' => 4,
        b'q' | b'Q' | b'd' => 8,
        b'N' => 16,
        b'Z' => 64,
        other => unreachable!("format letter {} is not used", other as char),
    }
}

/// A message's whole length, header included, as its FMT says.
fn message_len(format: &str) -> usize {
    3 + format.bytes().map(field_len).sum::<usize>()
}

fn fixed<const N: usize>(s: &str) -> [u8; N] {
    let mut out = [0u8; N];
    let n = s.len().min(N);
    out[..n].copy_from_slice(&s.as_bytes()[..n]);
    out
}

fn time_us(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e6).round() as u64
}

/// The writer's side: encodes records into the file.
struct Encoder<W: Write> {
    out: W,
    buf: Vec<u8>,
    /// GPS time at simulation time 0, s since the GPS epoch: the wall clock when the
    /// log began (readers take the log's time from the GPS messages).
    gps_epoch_s: f64,
}

/// Seconds from the Unix epoch to the GPS epoch (1980-01-06), and GPS's leap seconds.
const GPS_FROM_UNIX_S: f64 = 315_964_800.0;
const GPS_LEAP_S: f64 = 18.0;
const WEEK_S: f64 = 604_800.0;

fn gps_epoch_now_s() -> f64 {
    let unix = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64());
    (unix - GPS_FROM_UNIX_S + GPS_LEAP_S).max(0.0)
}

impl<W: Write> Encoder<W> {
    fn header(&mut self, id: u8) {
        self.buf.clear();
        self.buf.extend_from_slice(&HEAD);
        self.buf.push(id);
    }

    fn formats(&mut self) -> io::Result<()> {
        let fmt_format = "BBnNZ";
        for (id, name, format, columns) in
            std::iter::once((FMT_TYPE, "FMT", fmt_format, "Type,Length,Name,Format,Columns")).chain(FORMATS)
        {
            self.header(FMT_TYPE);
            self.buf.push(id);
            self.buf.push(message_len(format) as u8);
            self.buf.extend_from_slice(&fixed::<4>(name));
            self.buf.extend_from_slice(&fixed::<16>(format));
            self.buf.extend_from_slice(&fixed::<64>(columns));
            self.out.write_all(&self.buf)?;
        }
        Ok(())
    }

    fn record(&mut self, r: &Record) -> io::Result<()> {
        let f32s = |buf: &mut Vec<u8>, xs: &[f32]| xs.iter().for_each(|x| buf.extend_from_slice(&x.to_le_bytes()));
        match *r {
            Record::Parm { t_us, name, value } => {
                self.header(129);
                self.buf.extend_from_slice(&t_us.to_le_bytes());
                self.buf.extend_from_slice(&name);
                f32s(&mut self.buf, &[value]);
            }
            Record::Msg { t_us, text } => {
                self.header(130);
                self.buf.extend_from_slice(&t_us.to_le_bytes());
                self.buf.extend_from_slice(&text);
            }
            Record::Mode { t_us, mode } => {
                self.header(131);
                self.buf.extend_from_slice(&t_us.to_le_bytes());
                self.buf.extend_from_slice(&[mode, mode, 0]);
            }
            Record::Cmd { t_us, total, num, id, p, lat_e7, lon_e7, alt_m, frame } => {
                self.header(132);
                self.buf.extend_from_slice(&t_us.to_le_bytes());
                for x in [total, num, id] {
                    self.buf.extend_from_slice(&x.to_le_bytes());
                }
                f32s(&mut self.buf, &p);
                self.buf.extend_from_slice(&lat_e7.to_le_bytes());
                self.buf.extend_from_slice(&lon_e7.to_le_bytes());
                f32s(&mut self.buf, &[alt_m]);
                self.buf.push(frame);
            }
            Record::Flight { t_us, t } => {
                let ts = t_us.to_le_bytes();
                self.header(133);
                self.buf.extend_from_slice(&ts);
                f32s(&mut self.buf, &[t.nav_roll_deg, t.roll_deg, t.pitch_deg, t.yaw_deg]);
                self.out.write_all(&self.buf)?;
                self.header(134);
                self.buf.extend_from_slice(&ts);
                f32s(&mut self.buf, &[t.nav_roll_deg, t.roll_deg, t.pitch_deg, t.throttle_pct, t.airspeed_mps]);
                self.out.write_all(&self.buf)?;
                self.header(135);
                self.buf.extend_from_slice(&ts);
                f32s(
                    &mut self.buf,
                    &[
                        t.wp_dist_m,
                        t.target_bearing_deg,
                        t.xtrack_m,
                        t.altitude_error_m,
                        t.airspeed_error_mps,
                        t.target_alt_m,
                        t.target_airspeed_mps,
                    ],
                );
                self.out.write_all(&self.buf)?;
                self.header(136);
                self.buf.extend_from_slice(&ts);
                // Instance 0, status 3: a 3D fix (the simulated GPS always has one).
                self.buf.extend_from_slice(&[0, 3]);
                let gps_s = self.gps_epoch_s + t_us as f64 * 1e-6;
                let week = (gps_s / WEEK_S).floor();
                self.buf.extend_from_slice(&(((gps_s - week * WEEK_S) * 1e3) as u32).to_le_bytes());
                self.buf.extend_from_slice(&(week as u16).to_le_bytes());
                // SITL's satellites and HDOP.
                self.buf.push(10);
                f32s(&mut self.buf, &[1.21]);
                self.buf.extend_from_slice(&t.lat_e7.to_le_bytes());
                self.buf.extend_from_slice(&t.lon_e7.to_le_bytes());
                f32s(&mut self.buf, &[t.alt_m, t.groundspeed_mps, t.course_deg, -t.climb_mps]);
                self.out.write_all(&self.buf)?;
                self.header(138);
                self.buf.extend_from_slice(&ts);
                f32s(&mut self.buf, &[t.xi, t.xi_cmd]);
                self.buf.push(t.controller);
                f32s(&mut self.buf, &[t.solve_us, t.ctrl_load]);
                self.buf.extend_from_slice(&t.ctrl_fails.to_le_bytes());
            }
            Record::Bat { t_us, volt, curr, used_mah, used_wh, rem_pct } => {
                self.header(137);
                self.buf.extend_from_slice(&t_us.to_le_bytes());
                self.buf.push(0);
                f32s(&mut self.buf, &[volt, curr, used_mah, used_wh]);
                self.buf.push(rem_pct);
            }
        }
        self.out.write_all(&self.buf)
    }
}

/// A log being written: the loop's handle.
pub struct FlightLog {
    path: PathBuf,
    tx: Option<SyncSender<Record>>,
    dropped: u64,
    written: Arc<AtomicU64>,
    writer: Option<JoinHandle<io::Result<()>>>,
    next_sample_s: f64,
    next_battery_s: f64,
    mode: Option<FlightMode>,
}

impl FlightLog {
    /// Starts a log at `path` (created or truncated).
    pub fn create(path: &Path) -> Result<Self, LogError> {
        let io_err = |source| LogError::Io { path: path.to_owned(), source };
        let file = File::create(path).map_err(io_err)?;
        let mut encoder = Encoder { out: BufWriter::new(file), buf: Vec::with_capacity(128), gps_epoch_s: gps_epoch_now_s() };
        encoder.formats().map_err(io_err)?;
        let (tx, rx) = sync_channel(CHANNEL_RECORDS);
        let written = Arc::new(AtomicU64::new(0));
        let count = written.clone();
        let writer = std::thread::Builder::new()
            .name("dataflash".into())
            .spawn(move || write_records(encoder, rx, &count))
            .map_err(io_err)?;
        Ok(FlightLog {
            path: path.to_owned(),
            tx: Some(tx),
            dropped: 0,
            written,
            writer: Some(writer),
            next_sample_s: f64::NEG_INFINITY,
            next_battery_s: f64::NEG_INFINITY,
            mode: None,
        })
    }

    /// Starts the next numbered log in `dir`, as ArduPilot names them
    /// (`00000001.BIN`, ...; `LASTLOG.TXT` holds the last number).
    pub fn create_in(dir: &Path) -> Result<Self, LogError> {
        let io_err = |source| LogError::Io { path: dir.to_owned(), source };
        std::fs::create_dir_all(dir).map_err(io_err)?;
        let last = mavlink_bridge::logs::list(dir).map_err(io_err)?.last().map_or(0, |(n, _)| *n);
        let number = last + 1;
        std::fs::write(dir.join("LASTLOG.TXT"), format!("{number}\r\n")).map_err(io_err)?;
        Self::create(&dir.join(mavlink_bridge::logs::file_name(number)))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn send(&mut self, record: Record) {
        let Some(tx) = &self.tx else { return };
        match tx.try_send(record) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => self.dropped += 1,
            // The writer stopped on an error, which finish() reports.
            Err(TrySendError::Disconnected(_)) => self.dropped += 1,
        }
    }

    /// PARM for every parameter (at the start and after changes).
    pub fn params(&mut self, time_s: f64, params: &ParamTable) {
        for (d, value) in params.iter() {
            self.param(time_s, d.name, value);
        }
    }

    /// PARM for one parameter.
    pub fn param(&mut self, time_s: f64, name: &str, value: f64) {
        self.send(Record::Parm { t_us: time_us(time_s), name: fixed(name), value: value as f32 });
    }

    /// MSG: an operator text, as the vehicle sent it.
    pub fn text(&mut self, time_s: f64, text: &str) {
        self.send(Record::Msg { t_us: time_us(time_s), text: fixed(text) });
    }

    /// CMD for every item of the mission loaded (ArduPilot numbering: item 1 first).
    pub fn mission(&mut self, time_s: f64, mission: &Mission) {
        let total = mission.items.len().min(usize::from(u16::MAX - 1)) as u16 + 1;
        for (i, item) in mission.items.iter().enumerate().take(usize::from(total - 1)) {
            let raw = missions::item::to_raw(item, 1);
            let p = &raw.params;
            let e7 = |deg: f64| if deg.is_finite() { (deg * 1e7).round() as i32 } else { 0 };
            self.send(Record::Cmd {
                t_us: time_us(time_s),
                total,
                num: i as u16 + 1,
                id: raw.command,
                p: [p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32],
                lat_e7: e7(p[4]),
                lon_e7: e7(p[5]),
                alt_m: p[6] as f32,
                frame: raw.frame,
            });
        }
    }

    /// After each step: the flight messages at [`SAMPLE_HZ`], BAT at 1 Hz, MODE on a change.
    /// `mode_number` is the mode's number on the wire (ArduPlane's custom mode).
    pub fn step(&mut self, t: &VehicleTelemetry, mode_number: u8) {
        let t_us = time_us(t.time_s);
        if self.mode != Some(t.mode) {
            self.mode = Some(t.mode);
            self.send(Record::Mode { t_us, mode: mode_number });
        }
        if t.time_s >= self.next_sample_s {
            self.next_sample_s = t.time_s + 1.0 / SAMPLE_HZ - 1e-9;
            self.send(Record::Flight { t_us, t: row_of_telemetry(t) });
        }
        if t.time_s >= self.next_battery_s {
            self.next_battery_s = t.time_s + 1.0 - 1e-9;
            let b = &t.battery;
            self.send(Record::Bat {
                t_us,
                volt: b.voltage_v as f32,
                curr: b.current_a as f32,
                used_mah: b.consumed_mah as f32,
                used_wh: b.consumed_wh as f32,
                rem_pct: (b.remaining * 100.0).round().clamp(0.0, 100.0) as u8,
            });
        }
    }

    /// Ends the log: the writer drains the channel, flushes and syncs the file.
    pub fn finish(mut self) -> Result<LogSummary, LogError> {
        self.tx = None;
        let path = self.path.clone();
        let joined = self.writer.take().map(JoinHandle::join);
        match joined {
            Some(Ok(Ok(()))) | None => {}
            Some(Ok(Err(source))) => return Err(LogError::Io { path, source }),
            Some(Err(_)) => return Err(LogError::Writer { path }),
        }
        Ok(LogSummary { path, written: self.written.load(Ordering::Relaxed), dropped: self.dropped })
    }
}

fn row_of_telemetry(t: &VehicleTelemetry) -> Row {
    let deg = |rad: f64| rad.to_degrees() as f32;
    let e7 = |deg: f64| (deg * 1e7).round() as i32;
    Row {
        nav_roll_deg: deg(t.nav_roll_rad),
        roll_deg: deg(t.roll_rad),
        pitch_deg: deg(t.theta_rad),
        yaw_deg: deg(t.heading_rad.rem_euclid(std::f64::consts::TAU)),
        throttle_pct: (t.throttle * 100.0) as f32,
        airspeed_mps: t.airspeed_mps as f32,
        wp_dist_m: t.wp_distance_m as f32,
        target_bearing_deg: deg(t.target_bearing_rad.rem_euclid(std::f64::consts::TAU)),
        xtrack_m: t.xtrack_error_m as f32,
        altitude_error_m: (t.setpoints.altitude_amsl_m - t.altitude_amsl_m) as f32,
        airspeed_error_mps: (t.setpoints.airspeed_mps - t.airspeed_mps) as f32,
        target_alt_m: t.setpoints.altitude_amsl_m as f32,
        target_airspeed_mps: t.setpoints.airspeed_mps as f32,
        lat_e7: e7(t.lat_deg),
        lon_e7: e7(t.lon_deg),
        alt_m: t.altitude_amsl_m as f32,
        groundspeed_mps: t.groundspeed_mps as f32,
        course_deg: deg(t.velocity_east_mps.atan2(t.velocity_north_mps).rem_euclid(std::f64::consts::TAU)),
        climb_mps: t.climb_rate_mps as f32,
        xi: t.xi as f32,
        xi_cmd: t.xi_cmd as f32,
        controller: t.controller as u8,
        solve_us: (t.ctrl_solve_time_s * 1e6) as f32,
        ctrl_load: t.ctrl_load as f32,
        ctrl_fails: t.ctrl_fail_count.min(u64::from(u32::MAX)) as u32,
    }
}

/// A headless flight's log, one per controller flown (`fly`'s `flight-<controller>.BIN`
/// beside `timeseries.csv`), fed from the samples at the scenario's output step.
pub struct FlightLogSink {
    dir: PathBuf,
    log: Option<FlightLog>,
    home: Home,
    controller: u8,
    last: Option<(f64, f64, f64)>,
    summaries: Vec<LogSummary>,
    error: Option<LogError>,
}

impl FlightLogSink {
    pub fn new(dir: &Path) -> Self {
        FlightLogSink {
            dir: dir.to_owned(),
            log: None,
            home: Home::default(),
            controller: u8::MAX,
            last: None,
            summaries: Vec::new(),
            error: None,
        }
    }

    fn close(&mut self) {
        if let Some(log) = self.log.take() {
            match log.finish() {
                Ok(s) => self.summaries.push(s),
                Err(e) => self.error = Some(e),
            }
        }
    }

    /// Ends the last log; the logs written, or the first error.
    pub fn finish(mut self) -> Result<Vec<LogSummary>, LogError> {
        self.close();
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.summaries),
        }
    }
}

impl SampleSink for FlightLogSink {
    fn begin(&mut self, controller: &str, home: &Home) {
        self.close();
        self.home = *home;
        self.last = None;
        let kind = autopilot::control::ControllerKind::ALL.iter().position(|k| k.as_str() == controller);
        self.controller = kind.map_or(u8::MAX, |i| i as u8);
        match FlightLog::create(&self.dir.join(format!("flight-{controller}.BIN"))) {
            Ok(mut log) => {
                log.text(0.0, &format!("morphsim fly: controller {controller}"));
                self.log = Some(log);
            }
            Err(e) => self.error = Some(e),
        }
    }

    fn sample(&mut self, s: &Sample) {
        let Some(log) = &mut self.log else { return };
        let (lat, lon) = self.home.tangent_plane().to_geodetic(s.state.north, s.state.east);
        // Ground speed and course from the track: the sample holds no wind.
        let (speed, course) = match self.last {
            Some((t, n, e)) if s.time_s > t => {
                let (vn, ve) = ((s.state.north - n) / (s.time_s - t), (s.state.east - e) / (s.time_s - t));
                (vn.hypot(ve), ve.atan2(vn))
            }
            _ => (f64::NAN, f64::NAN),
        };
        self.last = Some((s.time_s, s.state.north, s.state.east));
        let deg = |rad: f64| rad.to_degrees() as f32;
        let nan = f32::NAN;
        let (target_airspeed, target_alt) = (s.reference[0], s.reference[4]);
        let row = Row {
            nav_roll_deg: nan,
            roll_deg: deg(s.state.bank),
            pitch_deg: deg(s.state.theta),
            yaw_deg: deg(s.state.heading.rem_euclid(std::f64::consts::TAU)),
            throttle_pct: (s.throttle * 100.0) as f32,
            airspeed_mps: s.state.airspeed as f32,
            wp_dist_m: nan,
            target_bearing_deg: nan,
            xtrack_m: nan,
            altitude_error_m: (target_alt - s.state.altitude) as f32,
            airspeed_error_mps: (target_airspeed - s.state.airspeed) as f32,
            target_alt_m: target_alt as f32,
            target_airspeed_mps: target_airspeed as f32,
            lat_e7: (lat * 1e7).round() as i32,
            lon_e7: (lon * 1e7).round() as i32,
            alt_m: s.state.altitude as f32,
            groundspeed_mps: speed as f32,
            course_deg: deg(course.rem_euclid(std::f64::consts::TAU)),
            climb_mps: s.state.climb_rate_mps() as f32,
            xi: s.xi as f32,
            xi_cmd: s.xi_command as f32,
            controller: self.controller,
            solve_us: s.solve_us as f32,
            ctrl_load: nan,
            ctrl_fails: 0,
        };
        log.send(Record::Flight { t_us: time_us(s.time_s), t: row });
    }
}

fn write_records(mut encoder: Encoder<BufWriter<File>>, rx: Receiver<Record>, written: &AtomicU64) -> io::Result<()> {
    for record in rx {
        encoder.record(&record)?;
        written.fetch_add(1, Ordering::Relaxed);
    }
    encoder.out.flush()?;
    encoder.out.get_ref().sync_all()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_fit_arduplanes_fields() {
        for (_, name, format, columns) in FORMATS {
            assert!(name.len() <= 4 && format.len() <= 16 && columns.len() <= 64, "{name}");
            assert_eq!(format.len(), columns.split(',').count(), "{name}");
            assert!(message_len(format) <= 255, "{name}");
        }
    }

    #[test]
    fn every_record_has_the_length_its_fmt_says() {
        let t = VehicleTelemetry::level_at(5000.0, 40.0, Default::default());
        let mut e = Encoder { out: Vec::new(), buf: Vec::new(), gps_epoch_s: 1e9 };
        let s = row_of_telemetry(&t);
        let records = [
            (129, Record::Parm { t_us: 1, name: fixed("THR_MAX"), value: 100.0 }),
            (130, Record::Msg { t_us: 1, text: fixed("ArduPilot Ready") }),
            (131, Record::Mode { t_us: 1, mode: 10 }),
            (132, Record::Cmd { t_us: 1, total: 2, num: 1, id: 16, p: [0.0; 4], lat_e7: 1, lon_e7: 2, alt_m: 3.0, frame: 0 }),
            (137, Record::Bat { t_us: 1, volt: 12.0, curr: 1.0, used_mah: 0.0, used_wh: 0.0, rem_pct: 100 }),
        ];
        for (id, r) in records {
            e.out.clear();
            e.record(&r).unwrap();
            let format = FORMATS.iter().find(|f| f.0 == id).unwrap().2;
            assert_eq!(e.out.len(), message_len(format), "{id}");
        }
        e.out.clear();
        e.record(&Record::Flight { t_us: 1, t: s }).unwrap();
        let flight: usize =
            [133, 134, 135, 136, 138].iter().map(|id| message_len(FORMATS.iter().find(|f| f.0 == *id).unwrap().2)).sum();
        assert_eq!(e.out.len(), flight);
    }
}
