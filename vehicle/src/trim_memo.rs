//! The bare pilot's trims, remembered across the flights of one process.
//!
//! A bare pilot re-trims at every integration step its airframe's xi moves (its
//! reference is the trim at the current xi), and a sweep's flights at one
//! operating point fly the same morph ramp: the same xi at every step, whatever
//! they vary. A full Newton trim per step was most of such a flight's time. The
//! trim is a pure function of the aircraft, the operating point and xi, so a memo
//! keyed by them, bit for bit, gives what a fresh solve gives: a sweep writes the
//! same rows with or without it.
//!
//! A memo holds one aircraft and operating point (its key their round-trip
//! `Debug` form, so equal keys are equal inputs); at most [`MEMOS`] are kept, the
//! least recently used going first, each at most [`TRIMS_PER_MEMO`] trims (beyond,
//! trims are solved and not kept).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::{Arc, Mutex};

use sim::{Aircraft, Trim};

use crate::pilot::OperatingPoint;

/// Memos kept: operating points a process flies at once.
pub const MEMOS: usize = 16;
/// Trims one memo keeps: a 30 s morph ramp on 10 ms steps is 3000.
pub const TRIMS_PER_MEMO: usize = 1 << 16;

/// The trims of one aircraft at one operating point, by the bits of xi
/// (`None`: no trim there).
#[derive(Debug, Default)]
pub struct TrimMemo {
    trims: Mutex<HashMap<u64, Option<Trim>, BuildHasherDefault<XiHasher>>>,
}

/// A hasher for the bits of xi: one multiply, where the default SipHash costs
/// more than the rest of a lookup. The keys are ours, not an adversary's.
#[derive(Default)]
struct XiHasher(u64);

impl Hasher for XiHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        }
    }

    fn write_u64(&mut self, v: u64) {
        // The high bits of the product mix every bit of v; HashMap indexes by the top ones too.
        self.0 = (self.0 ^ v).wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(29);
    }
}

static MEMO_TABLE: Mutex<Vec<(String, Arc<TrimMemo>)>> = Mutex::new(Vec::new());

impl TrimMemo {
    /// The process's memo for `aircraft` at `point` (made if new).
    pub fn shared(aircraft: &Aircraft, point: &OperatingPoint) -> Arc<TrimMemo> {
        let key = format!("{aircraft:?}|{:?}|{:?}|{:?}", point.airspeed_mps, point.altitude_m, point.flight_path_rad);
        // A poisoned lock (a panic elsewhere while it was held) only turns sharing off.
        let Ok(mut memos) = MEMO_TABLE.lock() else {
            return Arc::new(TrimMemo::default());
        };
        if let Some(pos) = memos.iter().position(|(k, _)| *k == key) {
            let entry = memos.remove(pos);
            let memo = Arc::clone(&entry.1);
            memos.push(entry);
            return memo;
        }
        if memos.len() >= MEMOS {
            memos.remove(0);
        }
        let memo = Arc::new(TrimMemo::default());
        memos.push((key, Arc::clone(&memo)));
        memo
    }

    /// `sim::trim(aircraft, point, xi)` (None where it has none), from the memo when
    /// known. `aircraft` and `point` must be the memo's ([`Self::shared`]).
    pub fn trim(&self, aircraft: &Aircraft, point: &OperatingPoint, xi: f64) -> Option<Trim> {
        let key = xi.to_bits();
        if let Some(known) = self.trims.lock().ok().and_then(|t| t.get(&key).copied()) {
            return known;
        }
        let solved = sim::trim(aircraft, point.airspeed_mps, point.altitude_m, xi, point.flight_path_rad).ok();
        if let Ok(mut trims) = self.trims.lock() {
            if trims.len() < TRIMS_PER_MEMO {
                trims.insert(key, solved);
            }
        }
        solved
    }

    /// Trims held.
    pub fn len(&self) -> usize {
        self.trims.lock().map_or(0, |t| t.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(airspeed_mps: f64) -> OperatingPoint {
        OperatingPoint { airspeed_mps, altitude_m: 5000.0, flight_path_rad: 0.0 }
    }

    /// A remembered trim is the fresh solve's, bit for bit, and so is a miss where
    /// there is no trim; one aircraft and point share a memo, another point or a
    /// changed aircraft gets its own.
    #[test]
    fn remembers_the_solves_bit_for_bit_per_aircraft_and_point() {
        let ac = Aircraft::default_aircraft();
        let p = point(40.5);
        let memo = TrimMemo::shared(&ac, &p);
        assert!(Arc::ptr_eq(&memo, &TrimMemo::shared(&ac, &p)));
        assert!(!Arc::ptr_eq(&memo, &TrimMemo::shared(&ac, &point(41.5))));
        let heavier = Aircraft { mass_kg: ac.mass_kg * 1.1, ..ac.clone() };
        assert!(!Arc::ptr_eq(&memo, &TrimMemo::shared(&heavier, &p)));
        for xi in [0.0, 0.123_456_789, 0.5, 1.0] {
            let fresh = sim::trim(&ac, 40.5, 5000.0, xi, 0.0).ok();
            assert!(fresh.is_some());
            assert_eq!(memo.trim(&ac, &p, xi), fresh);
            assert_eq!(memo.trim(&ac, &p, xi), fresh, "remembered");
        }
        assert_eq!(memo.trim(&ac, &p, 1.5), None, "xi outside [0, 1] has no trim");
        assert_eq!(memo.trim(&ac, &p, 1.5), None);
        assert_eq!(memo.len(), 5);
    }
}
