//! What a flight keeps of its integration steps, in memory that does not grow with
//! the number of steps: the summary's statistics accumulated at every step
//! ([`FlightStats`]), the samples at the scenario's `output_step_s` handed to a
//! [`SampleSink`] as they come (`timeseries.csv` is written while flying), and a
//! trace of at most [`TRACE_MAX`] of them for plots and tests, evenly thinned
//! beyond that.

use autopilot::vehicle::Home;
use missions::Scenario;
use sim::dynamics::LonVector;

use crate::flight::Sample;
use crate::summary::{Difference, InputUse};

/// Most output samples a flight keeps in memory (272 bytes each: 18 MB), 1.8 h
/// at the default 0.1 s output step. Longer flights keep every second, fourth,
/// ... of them; the sink (the CSV) still gets every one.
pub const TRACE_MAX: usize = 65_536;

/// Where the output samples go while a flight runs.
pub trait SampleSink {
    /// A flight starts: `controller` flies it on `home`'s tangent plane.
    fn begin(&mut self, controller: &str, home: &Home);
    fn sample(&mut self, s: &Sample);
}

/// Keeps nothing beyond the flight's record.
impl SampleSink for () {
    fn begin(&mut self, _: &str, _: &Home) {}
    fn sample(&mut self, _: &Sample) {}
}

/// Both, in turn (the CSV and the DataFlash log).
impl<A: SampleSink, B: SampleSink> SampleSink for (A, B) {
    fn begin(&mut self, controller: &str, home: &Home) {
        self.0.begin(controller, home);
        self.1.begin(controller, home);
    }
    fn sample(&mut self, s: &Sample) {
        self.0.sample(s);
        self.1.sample(s);
    }
}

impl<T: SampleSink> SampleSink for Option<T> {
    fn begin(&mut self, controller: &str, home: &Home) {
        if let Some(s) = self {
            s.begin(controller, home);
        }
    }
    fn sample(&mut self, sample: &Sample) {
        if let Some(s) = self {
            s.sample(sample);
        }
    }
}

/// Max-abs and mean square of a per-state difference, one step at a time.
#[derive(Clone, Copy, Debug, Default)]
pub struct DifferenceStats {
    max: LonVector,
    sq: LonVector,
    n: usize,
}

impl DifferenceStats {
    fn add(&mut self, d: &LonVector) {
        self.max = self.max.zip_map(d, |m, x| m.max(x.abs()));
        self.sq += d.component_mul(d);
        self.n += 1;
    }

    pub fn difference(&self) -> Difference {
        let rms = if self.n == 0 { self.sq } else { (self.sq / self.n as f64).map(f64::sqrt) };
        Difference::from_vectors(&self.max, &rms)
    }
}

/// Smallest and largest value seen.
#[derive(Clone, Copy, Debug)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

impl Default for Range {
    fn default() -> Self {
        Self { min: f64::INFINITY, max: f64::NEG_INFINITY }
    }
}

impl Range {
    fn add(&mut self, v: f64) {
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }
}

/// What one `[[pass]]` entry is judged on, over its window (t >= `after_s`).
#[derive(Clone, Debug)]
pub struct CriterionStats {
    after_s: f64,
    lpv_until_s: f64,
    pub deviation: DifferenceStats,
    /// Steps outside the paper's state box.
    pub outside_state_limits: u64,
    pub altitude_m: Range,
    pub airspeed_mps: Range,
    /// The LPV model against the plant over `after_s <= t < until_s`.
    pub lpv: DifferenceStats,
}

/// The summary's numbers, accumulated at every integration step.
#[derive(Clone, Debug)]
pub struct FlightStats {
    pub deviation: DifferenceStats,
    elevator_dev_deg: (f64, f64),
    throttle_dev_pct: (f64, f64),
    steps: usize,
    /// Steps outside the paper's state box.
    pub constraint_violations: u64,
    pub simulated_s: f64,
    /// Open loop: the LPV model against the plant, over the whole run and over t < `lpv_window_s`.
    pub lpv_whole_run: Option<DifferenceStats>,
    pub lpv_window_s: f64,
    pub lpv_before_window: DifferenceStats,
    /// One per `[[pass]]` entry of the scenario, in order.
    pub criteria: Vec<CriterionStats>,
}

impl FlightStats {
    pub fn new(scenario: &Scenario) -> Self {
        let criteria = scenario
            .pass
            .iter()
            .map(|c| CriterionStats {
                after_s: c.after_s,
                lpv_until_s: c.lpv_agreement.map_or(f64::NEG_INFINITY, |l| l.until_s),
                deviation: DifferenceStats::default(),
                outside_state_limits: 0,
                altitude_m: Range::default(),
                airspeed_mps: Range::default(),
                lpv: DifferenceStats::default(),
            })
            .collect();
        Self {
            deviation: DifferenceStats::default(),
            elevator_dev_deg: (0.0, 0.0),
            throttle_dev_pct: (0.0, 0.0),
            steps: 0,
            constraint_violations: 0,
            simulated_s: 0.0,
            lpv_whole_run: None,
            lpv_window_s: scenario.pass.iter().find_map(|p| p.lpv_agreement.map(|l| l.until_s)).unwrap_or(30.0),
            lpv_before_window: DifferenceStats::default(),
            criteria,
        }
    }

    /// Adds one integration step.
    pub fn add(&mut self, s: &Sample) {
        let deviation = s.state.lon() - s.reference;
        let outside = outside_state_limits(s);
        self.deviation.add(&deviation);
        let de = (s.elevator - s.reference_input[0]).to_degrees();
        let dt = 100.0 * (s.throttle - s.reference_input[1]);
        self.elevator_dev_deg = (self.elevator_dev_deg.0.max(de.abs()), self.elevator_dev_deg.1 + de * de);
        self.throttle_dev_pct = (self.throttle_dev_pct.0.max(dt.abs()), self.throttle_dev_pct.1 + dt * dt);
        self.steps += 1;
        self.constraint_violations += u64::from(outside);
        self.simulated_s = s.time_s;
        let lpv = s.lpv.map(|l| s.state.lon() - l);
        if let Some(d) = &lpv {
            self.lpv_whole_run.get_or_insert_with(DifferenceStats::default).add(d);
            if s.time_s < self.lpv_window_s {
                self.lpv_before_window.add(d);
            }
        }
        for c in self.criteria.iter_mut().filter(|c| s.time_s >= c.after_s) {
            c.deviation.add(&deviation);
            c.outside_state_limits += u64::from(outside);
            c.altitude_m.add(s.state.altitude);
            c.airspeed_mps.add(s.state.airspeed);
            if let Some(d) = lpv.filter(|_| s.time_s < c.lpv_until_s) {
                c.lpv.add(&d);
            }
        }
    }

    pub fn input_use(&self) -> InputUse {
        let n = self.steps.max(1) as f64;
        InputUse {
            elevator_max_abs_dev_deg: self.elevator_dev_deg.0,
            elevator_rms_dev_deg: (self.elevator_dev_deg.1 / n).sqrt(),
            throttle_max_abs_dev_pct: self.throttle_dev_pct.0,
            throttle_rms_dev_pct: (self.throttle_dev_pct.1 / n).sqrt(),
        }
    }
}

fn outside_state_limits(s: &Sample) -> bool {
    let x = s.state.lon();
    sim::paper::state_limits().iter().enumerate().any(|(i, (lo, hi))| x[i] < *lo || x[i] > *hi)
}

/// Takes every integration step's sample: statistics from each, every
/// `output_every`-th (and the last) to the sink and the trace.
pub struct Recorder<'s> {
    output_every: u64,
    step: u64,
    pending: Option<Sample>,
    last_output: Option<Sample>,
    outputs: usize,
    stride: usize,
    trace: Vec<Sample>,
    stats: FlightStats,
    sink: &'s mut dyn SampleSink,
}

impl<'s> Recorder<'s> {
    pub fn new(scenario: &Scenario, controller: &str, home: &Home, sink: &'s mut dyn SampleSink) -> Self {
        let i = &scenario.integration;
        sink.begin(controller, home);
        Self {
            output_every: ((i.output_step_s / i.step_s).round() as u64).max(1),
            step: 0,
            pending: None,
            last_output: None,
            outputs: 0,
            stride: 1,
            trace: Vec::new(),
            stats: FlightStats::new(scenario),
            sink,
        }
    }

    /// One integration step (the initial state first).
    pub fn add(&mut self, s: Sample) {
        self.stats.add(&s);
        if self.step % self.output_every == 0 {
            self.pending = None;
            self.output(s);
        } else {
            self.pending = Some(s);
        }
        self.step += 1;
    }

    fn output(&mut self, s: Sample) {
        self.sink.sample(&s);
        self.last_output = Some(s);
        if self.outputs % self.stride == 0 {
            if self.trace.len() >= TRACE_MAX {
                // Every other one kept, at twice the spacing from now on.
                let mut k = 0;
                self.trace.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride *= 2;
            }
            if self.outputs % self.stride == 0 {
                self.trace.push(s);
            }
        }
        self.outputs += 1;
    }

    /// The flight ended: the last sample goes out too; returns the trace (always
    /// ending with the last sample) and the statistics.
    pub fn finish(mut self) -> (Vec<Sample>, FlightStats) {
        if let Some(s) = self.pending.take() {
            self.output(s);
        }
        if let Some(s) = self.last_output.filter(|s| self.trace.last().is_none_or(|t| t.time_s != s.time_s)) {
            self.trace.push(s);
        }
        (self.trace, self.stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Count(usize);
    impl SampleSink for Count {
        fn begin(&mut self, _: &str, _: &Home) {}
        fn sample(&mut self, _: &Sample) {
            self.0 += 1;
        }
    }

    fn sample(time_s: f64) -> Sample {
        Sample {
            time_s,
            xi: 0.0,
            xi_command: 0.0,
            state: sim::State::default(),
            reference: LonVector::zeros(),
            reference_input: sim::dynamics::InputVector::zeros(),
            elevator: 0.0,
            throttle: 0.0,
            disturbance: sim::Disturbance::default(),
            wing_alpha: 0.0,
            aero_airspeed_mps: 0.0,
            imu: sim::imu::ImuReading::default(),
            sideslip: 0.0,
            surfaces: Default::default(),
            bank_demand: 0.0,
            solve_us: 0.0,
            solver_status: "solved",
            morph: Default::default(),
            lpv: None,
        }
    }

    /// 300 000 steps at 0.01 s, output every 0.1 s: the sink gets every output
    /// step and the last, the trace at most TRACE_MAX of them, evenly spaced,
    /// ending with the last; the statistics count every step.
    #[test]
    fn the_trace_is_bounded_and_the_sink_gets_every_output_step() {
        let scenario = Scenario::from_toml_str(
            "name = \"t\"\nduration_s = 3000.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n",
            "t.toml",
        )
        .unwrap();
        let mut sink = Count(0);
        let mut r = Recorder::new(&scenario, "lqr", &Home::default(), &mut sink);
        let steps = 300_005;
        for k in 0..steps {
            r.add(sample(k as f64 * 0.01));
        }
        let (trace, stats) = r.finish();
        assert_eq!(sink.0, 30_001 + 1, "every 10th of {steps} steps and the last");
        assert_eq!(stats.steps, steps);
        assert!(trace.len() <= TRACE_MAX, "{}", trace.len());
        assert!((stats.simulated_s - trace.last().unwrap().time_s).abs() < 1e-12, "ends with the last step");
        let spacing: Vec<f64> = trace.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
        assert!(spacing[..spacing.len() - 1].iter().all(|d| (d - spacing[0]).abs() < 1e-6), "evenly spaced");

        // Past the cap the trace thins to every second output step.
        let mut nowhere = ();
        let mut r = Recorder::new(&scenario, "lqr", &Home::default(), &mut nowhere);
        for k in 0..(TRACE_MAX as u64 * 10 + 10) {
            r.add(sample(k as f64 * 0.01));
        }
        let (trace, _) = r.finish();
        assert!(trace.len() <= TRACE_MAX && trace.len() > TRACE_MAX / 2, "{}", trace.len());
        assert!((trace[1].time_s - trace[0].time_s - 0.2).abs() < 1e-9);
    }
}
