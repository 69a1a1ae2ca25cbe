//! Process-wide caches of what a controller builds from its model and
//! settings and never changes afterwards: the gain schedule ([`Schedule`]) and
//! the terminal table of the tube MPC and the paper's RMPC ([`TerminalTable`]).
//! A sweep flies many flights (and controllers) on one model and one settings
//! struct, so it builds each once instead of once per flight, and the tube MPC
//! and the RMPC share one table.
//!
//! A key holds every input of the build, numbers in Rust's round-trip `Debug`
//! form (so two keys are equal exactly when the inputs are, bit for bit), and the
//! builds are deterministic: a hit is the value a fresh build would give, and
//! a sweep writes the same rows with or without the cache. Errors are not
//! cached. At most [`ENTRIES`] of each are kept, the least recently used going first.

use std::sync::{Arc, Mutex};

use sim::dynamics::DisturbanceVector;
use sim::lpv::LpvModel;

use super::common::Core;
use super::schedule::Schedule;
use super::settings::WeightsSi;
use super::tube::TerminalTable;
use super::ControlError;

/// Entries kept per cache: operating points a process flies at once.
pub const ENTRIES: usize = 16;

/// A key's value once built; its lock is held while it is built.
type Slot<T> = Arc<Mutex<Option<Arc<T>>>>;
type Entries<T> = Mutex<Vec<(String, Slot<T>)>>;

static SCHEDULES: Entries<Schedule> = Mutex::new(Vec::new());
static TERMINAL_TABLES: Entries<TerminalTable> = Mutex::new(Vec::new());

/// The cached value of `key`, or `build()`'s (then cached). A key is built once:
/// the flights of a sweep start together, and one asking while another builds
/// waits for that build instead of making its own (a terminal table is a quarter
/// of a second).
fn get_or_build<T>(
    cache: &Entries<T>,
    key: &str,
    build: impl FnOnce() -> Result<T, ControlError>,
) -> Result<Arc<T>, ControlError> {
    // A poisoned lock (a panic elsewhere while it was held) only turns the cache off.
    let slot = match cache.lock() {
        Ok(mut entries) => match entries.iter().position(|(k, _)| k == key) {
            Some(pos) => {
                let entry = entries.remove(pos);
                let slot = Arc::clone(&entry.1);
                entries.push(entry);
                slot
            }
            None => {
                if entries.len() >= ENTRIES {
                    entries.remove(0);
                }
                let slot: Slot<T> = Arc::default();
                entries.push((key.to_owned(), Arc::clone(&slot)));
                slot
            }
        },
        Err(_) => return build().map(Arc::new),
    };
    // Only this key waits on its build; other keys stay available meanwhile.
    let Ok(mut value) = slot.lock() else {
        return build().map(Arc::new);
    };
    if let Some(v) = value.as_ref() {
        return Ok(Arc::clone(v));
    }
    let built = Arc::new(build()?);
    *value = Some(Arc::clone(&built));
    Ok(built)
}

/// The key of a schedule: every input of [`Schedule::new`].
pub(crate) fn schedule_key(model: &LpvModel, ts: f64, weights: &WeightsSi, w_max: &DisturbanceVector, points: usize) -> String {
    format!("{model:?}|{ts:?}|{weights:?}|{w_max:?}|{points}")
}

/// [`Schedule::new`] through the cache.
pub(crate) fn schedule(
    model: &LpvModel,
    ts: f64,
    weights: &WeightsSi,
    w_max: &DisturbanceVector,
    points: usize,
) -> Result<Arc<Schedule>, ControlError> {
    let key = schedule_key(model, ts, weights, w_max, points);
    get_or_build(&SCHEDULES, &key, || Schedule::new(model, ts, weights, w_max, points))
}

/// [`TerminalTable::new`] through the cache: the core's schedule (by its key),
/// terminal box and limits are all it reads.
pub(crate) fn terminal_table(core: &Core) -> Result<Arc<TerminalTable>, ControlError> {
    get_or_build(&TERMINAL_TABLES, &terminal_key(core), || TerminalTable::new(core))
}

fn terminal_key(core: &Core) -> String {
    format!("{}|{:?}|{:?}", core.sched_key, core.settings.terminal_box, core.limits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ControllerSettings;
    use std::cell::Cell;

    /// A cache builds a key once and hands out that build; a new key beyond
    /// [`ENTRIES`] evicts the least recently used one; an error is not kept.
    #[test]
    fn builds_once_per_key_and_evicts_the_oldest() {
        let cache: Entries<usize> = Mutex::new(Vec::new());
        let builds = Cell::new(0);
        let get = |key: &str| {
            get_or_build(&cache, key, || {
                builds.set(builds.get() + 1);
                Ok(builds.get())
            })
            .unwrap()
        };
        let first = get("a");
        assert!(Arc::ptr_eq(&first, &get("a")) && builds.get() == 1);
        for k in 0..ENTRIES - 1 {
            get(&k.to_string());
        }
        get("a"); // now the most recently used
        get("new");
        assert_eq!(builds.get(), ENTRIES + 1, "\"a\" stayed");
        get("0");
        assert_eq!(builds.get(), ENTRIES + 2, "\"0\" was the least recently used, and went");
        assert!(get_or_build(&cache, "bad", || Err(ControlError::Solver("no".into()))).is_err());
        assert_eq!(*get("bad"), ENTRIES + 3, "the error was not cached");
    }

    /// Flights asking for one key at once get one build: the later ones wait
    /// for the first's instead of building it again.
    #[test]
    fn a_key_asked_for_at_once_is_built_once() {
        let cache: Entries<usize> = Mutex::new(Vec::new());
        let builds = std::sync::atomic::AtomicUsize::new(0);
        let start = std::sync::Barrier::new(4);
        let values: Vec<Arc<usize>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..4)
                .map(|_| {
                    s.spawn(|| {
                        start.wait();
                        get_or_build(&cache, "table", || {
                            std::thread::sleep(std::time::Duration::from_millis(50));
                            Ok(builds.fetch_add(1, std::sync::atomic::Ordering::SeqCst))
                        })
                        .unwrap()
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert_eq!(builds.load(std::sync::atomic::Ordering::SeqCst), 1);
        assert!(values.iter().all(|v| Arc::ptr_eq(v, &values[0])));
    }

    /// The keys tell apart what the builds do: the same inputs give one key (and
    /// the same build, bit for bit); another terminal box another table key but
    /// the same schedule; a shared build is what a fresh one gives.
    #[test]
    fn keys_follow_the_inputs_and_builds_are_deterministic() {
        let ac = sim::Aircraft::default_aircraft();
        let m = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let s = ControllerSettings::default();
        let a = Core::new(&s, &m, s.limits_si(&ac)).unwrap();
        let b = Core::new(&s, &m, s.limits_si(&ac)).unwrap();
        assert_eq!(a.sched_key, b.sched_key);
        let mut other = ControllerSettings::default();
        other.terminal_box.alpha_deg = 1.5;
        let c = Core::new(&other, &m, other.limits_si(&ac)).unwrap();
        assert_eq!(a.sched_key, c.sched_key, "the schedule does not depend on the terminal box");
        let faster = ControllerSettings { sample_time_s: 0.05, ..ControllerSettings::default() };
        assert_ne!(a.sched_key, Core::new(&faster, &m, faster.limits_si(&ac)).unwrap().sched_key);
        assert_ne!(terminal_key(&a), terminal_key(&c));
        let shared = terminal_table(&a).unwrap();
        assert_eq!(format!("{:?}", TerminalTable::new(&b).unwrap()), format!("{shared:?}"), "a hit is a fresh build");
        let fresh = Schedule::new(&m, s.sample_time_s, &a.weights, &a.w_max, s.schedule_points).unwrap();
        assert_eq!(format!("{fresh:?}"), format!("{:?}", a.sched));
    }
}
