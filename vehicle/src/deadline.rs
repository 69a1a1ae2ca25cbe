//! The deadline monitor: how long each control step's computation took against
//! its wall-time budget, the controller's sample time divided by the speed-up
//! the driver paces the simulation at (in real time, the sample time itself).
//! A step over budget is a deadline miss: a real flight computer would have
//! sent its command late.
//!
//! The monitor is told measured durations; it never reads a clock (the vehicle,
//! in the binary, times the step). Memory is fixed: step times go into a
//! logarithmic histogram (10 bins per decade from 1 us to 10 s, so a percentile
//! is known to within a factor 10^0.1 = 1.26, and reported as its bin's upper
//! edge: never optimistic), the maximum is exact.

use serde::Serialize;

/// Bins per decade of the step-time histogram.
const BINS_PER_DECADE: usize = 10;
/// Smallest resolved step time, s (faster steps share the first bin).
const SMALLEST_S: f64 = 1e-6;
/// Decades from [`SMALLEST_S`] up (1 us to 10 s); slower steps share the last bin.
const DECADES: usize = 7;
const BINS: usize = BINS_PER_DECADE * DECADES;

/// What the monitor has seen, for a summary or a test.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct DeadlineStats {
    /// Control steps timed.
    pub steps: u64,
    /// Steps over their budget.
    pub misses: u64,
    /// Budget of the last step, s of wall time.
    pub budget_s: f64,
    /// Median step time, s (histogram bin's upper edge).
    pub p50_s: f64,
    /// 99th-percentile step time, s (histogram bin's upper edge).
    pub p99_s: f64,
    /// Longest step, s.
    pub max_s: f64,
    /// Longest step over its budget.
    pub max_load: f64,
}

#[derive(Clone, Debug)]
pub struct DeadlineMonitor {
    steps: u64,
    misses: u64,
    budget_s: f64,
    max_s: f64,
    max_load: f64,
    histogram: [u64; BINS],
    /// Whole second of simulation time the current load window covers.
    window: i64,
    window_peak: f64,
    /// Peak load of the last complete window.
    last_peak: f64,
}

impl Default for DeadlineMonitor {
    fn default() -> Self {
        Self {
            steps: 0,
            misses: 0,
            budget_s: 0.0,
            max_s: 0.0,
            max_load: 0.0,
            histogram: [0; BINS],
            window: 0,
            window_peak: 0.0,
            last_peak: 0.0,
        }
    }
}

fn bin(step_s: f64) -> usize {
    let decades = (step_s / SMALLEST_S).log10();
    if decades.is_nan() || decades <= 0.0 {
        return 0;
    }
    ((decades * BINS_PER_DECADE as f64) as usize).min(BINS - 1)
}

fn upper_edge(bin: usize) -> f64 {
    SMALLEST_S * 10f64.powf((bin + 1) as f64 / BINS_PER_DECADE as f64)
}

impl DeadlineMonitor {
    /// Records one control step that took `step_s` of wall time against a budget of
    /// `budget_s`, at simulation time `time_s` (for the one-second load window).
    /// A non-finite or negative duration is not a measurement and is ignored.
    pub fn record(&mut self, step_s: f64, budget_s: f64, time_s: f64) {
        if !(step_s.is_finite() && step_s >= 0.0 && budget_s.is_finite() && budget_s > 0.0) {
            return;
        }
        self.steps += 1;
        if step_s > budget_s {
            self.misses += 1;
        }
        self.budget_s = budget_s;
        self.max_s = self.max_s.max(step_s);
        let load = step_s / budget_s;
        self.max_load = self.max_load.max(load);
        self.histogram[bin(step_s)] += 1;
        let window = if time_s.is_finite() { time_s.floor() as i64 } else { self.window };
        if window != self.window {
            // The window just finished is the last complete one (an empty gap reads 0).
            self.last_peak = if window == self.window + 1 { self.window_peak } else { 0.0 };
            self.window = window;
            self.window_peak = 0.0;
        }
        self.window_peak = self.window_peak.max(load);
    }

    pub fn misses(&self) -> u64 {
        self.misses
    }

    /// Peak step time over budget in the last complete second of simulation time
    /// (what SYS_STATUS `load` reports, times 1000).
    pub fn load(&self) -> f64 {
        self.last_peak
    }

    fn percentile(&self, p: f64) -> f64 {
        if self.steps == 0 {
            return 0.0;
        }
        let rank = ((p / 100.0) * self.steps as f64).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (i, n) in self.histogram.iter().enumerate() {
            seen += n;
            if seen >= rank {
                return upper_edge(i).min(self.max_s.max(SMALLEST_S));
            }
        }
        self.max_s
    }

    pub fn stats(&self) -> DeadlineStats {
        DeadlineStats {
            steps: self.steps,
            misses: self.misses,
            budget_s: self.budget_s,
            p50_s: self.percentile(50.0),
            p99_s: self.percentile(99.0),
            max_s: self.max_s,
            max_load: self.max_load,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn misses_and_percentiles_of_given_durations() {
        let mut m = DeadlineMonitor::default();
        // 98 steps of 1 ms and 2 of 150 ms against a 100 ms budget, 10 per second.
        for k in 0..100 {
            let step = if k == 40 || k == 90 { 0.150 } else { 0.001 };
            m.record(step, 0.1, k as f64 * 0.1);
        }
        let s = m.stats();
        assert_eq!((s.steps, s.misses), (100, 2));
        assert_eq!(s.max_s, 0.150);
        assert!((s.max_load - 1.5).abs() < 1e-12);
        assert!(s.p50_s >= 0.001 && s.p50_s <= 0.001 * 1.26, "p50 {}", s.p50_s);
        assert_eq!(s.p99_s, 0.150, "p99 (the bin edge, capped at the max)");
        // The last complete second is 8..9 s (1 ms steps only); the 150 ms step at
        // t = 9.0 s is in the window still open.
        assert!((m.load() - 0.01).abs() < 1e-12, "load {}", m.load());
        m.record(0.001, 0.1, 10.0);
        assert!((m.load() - 1.5).abs() < 1e-12, "the 9..10 s window had the 150 ms step");
    }

    #[test]
    fn nonsense_is_not_a_measurement() {
        let mut m = DeadlineMonitor::default();
        for (step, budget) in [(f64::NAN, 0.1), (-1.0, 0.1), (0.01, 0.0), (0.01, f64::INFINITY)] {
            m.record(step, budget, 0.0);
        }
        assert_eq!(m.stats(), DeadlineStats::default());
        m.record(0.0, 0.1, 0.0);
        m.record(1e3, 0.1, 0.0);
        assert_eq!(m.stats().misses, 1);
    }
}
