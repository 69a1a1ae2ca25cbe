//! Sweep axes: `KEY=START..END:STEP` parsing, the grid, and setting a number
//! at a dotted key path of a scenario.

use missions::Scenario;
use serde::Deserialize;

use super::{SweepError, MAX_FLIGHTS};

/// One swept axis: the keys it sets (all to the same value) and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub keys: Vec<String>,
    pub values: Vec<f64>,
}

impl Axis {
    /// Parses `KEY[,KEY...]=START..END:STEP` or `KEY[,KEY...]=VALUE`.
    pub fn parse(spec: &str) -> Result<Self, SweepError> {
        let bad = |reason: &str| SweepError::Spec { spec: spec.to_owned(), reason: reason.to_owned() };
        let (keys, range) = spec.split_once('=').ok_or_else(|| bad("expected KEY=START..END:STEP"))?;
        let keys: Vec<String> = keys.split(',').map(|k| k.trim().to_owned()).collect();
        if keys.iter().any(String::is_empty) {
            return Err(bad("empty key"));
        }
        let number = |s: &str| -> Result<f64, SweepError> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&format!("`{}` is not a finite number", s.trim())))
        };
        let values = match range.split_once("..") {
            None => vec![number(range)?],
            Some((start, rest)) => {
                let (end, step) = rest.split_once(':').ok_or_else(|| bad("a range needs a step: START..END:STEP"))?;
                let (start, end, step) = (number(start)?, number(end)?, number(step)?);
                if step <= 0.0 {
                    return Err(bad("STEP must be > 0"));
                }
                if end < start {
                    return Err(bad("END must be >= START"));
                }
                // Tolerance so that 0..1:0.1 ends on 1 despite rounding.
                let n = ((end - start) / step * (1.0 + 1e-9) + 1e-6).floor() + 1.0;
                if n > MAX_FLIGHTS as f64 {
                    return Err(bad(&format!("{n} values; at most {MAX_FLIGHTS}")));
                }
                (0..n as usize).map(|i| start + i as f64 * step).collect()
            }
        };
        Ok(Self { keys, values })
    }

    /// The axis's name in tables and plots.
    pub fn name(&self) -> String {
        self.keys.join(",")
    }
}

/// The cartesian product of the axes' values, first axis slowest.
pub fn grid(axes: &[Axis]) -> Vec<Vec<f64>> {
    let mut points = vec![Vec::new()];
    for axis in axes {
        points = points.iter().flat_map(|p| axis.values.iter().map(move |v| [&p[..], &[*v]].concat())).collect();
    }
    points
}

/// One step of a key path: a table key or an array index.
#[derive(Debug, PartialEq)]
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn parse_path(key: &str) -> Result<Vec<Step<'_>>, SweepError> {
    let bad = |reason: String| SweepError::Key { key: key.to_owned(), reason };
    let mut steps = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if name.is_empty() && rest.is_empty() {
            return Err(bad("empty path segment".into()));
        }
        if !name.is_empty() {
            match name.parse::<usize>() {
                Ok(i) if !steps.is_empty() => steps.push(Step::Index(i)),
                _ => steps.push(Step::Key(name)),
            }
        }
        while !rest.is_empty() {
            let inner = rest.strip_prefix('[').ok_or_else(|| bad(format!("unexpected `{rest}`")))?;
            let close = inner.find(']').ok_or_else(|| bad("unclosed `[`".into()))?;
            let index = inner[..close].parse::<usize>().map_err(|_| bad(format!("`[{}]` is not an index", &inner[..close])))?;
            if steps.is_empty() {
                return Err(bad("the path starts with an index".into()));
            }
            steps.push(Step::Index(index));
            rest = &inner[close + 1..];
        }
    }
    Ok(steps)
}

/// Sets the number at `key` in `root`. The key's parent must exist; a missing
/// leaf in an existing table is added (deserialising then names it if the
/// scenario has no such field). Integers stay integers.
pub fn set_number(root: &mut toml::Value, key: &str, value: f64) -> Result<(), SweepError> {
    let bad = |reason: String| SweepError::Key { key: key.to_owned(), reason };
    let steps = parse_path(key)?;
    let (last, parents) = steps.split_last().ok_or_else(|| bad("empty key".into()))?;
    let mut node = root;
    let mut at = String::new();
    for step in parents {
        node = match (step, node) {
            (Step::Key(k), toml::Value::Table(t)) => {
                t.get_mut(*k).ok_or_else(|| bad(format!("the scenario has no `{}`", join(&at, k))))?
            }
            (Step::Index(i), toml::Value::Array(a)) => {
                let len = a.len();
                a.get_mut(*i).ok_or_else(|| bad(format!("`{at}` has {len} entries, no [{i}]")))?
            }
            (Step::Key(k), _) => return Err(bad(format!("`{at}` is not a table, so it has no `{k}`"))),
            (Step::Index(i), _) => return Err(bad(format!("`{at}` is not an array, so it has no [{i}]"))),
        };
        at = match step {
            Step::Key(k) => join(&at, k),
            Step::Index(i) => format!("{at}[{i}]"),
        };
    }
    let integral = value.fract() == 0.0 && value.abs() < 9.0e15;
    let slot = match (last, node) {
        (Step::Key(k), toml::Value::Table(t)) => t.entry((*k).to_owned()).or_insert(if integral {
            // An integer deserialises into integer and float fields alike.
            toml::Value::Integer(value as i64)
        } else {
            toml::Value::Float(value)
        }),
        (Step::Index(i), toml::Value::Array(a)) => {
            let len = a.len();
            a.get_mut(*i).ok_or_else(|| bad(format!("`{at}` has {len} entries, no [{i}]")))?
        }
        (Step::Key(k), _) => return Err(bad(format!("`{at}` is not a table, so it has no `{k}`"))),
        (Step::Index(i), _) => return Err(bad(format!("`{at}` is not an array, so it has no [{i}]"))),
    };
    *slot = match slot {
        toml::Value::Float(_) => toml::Value::Float(value),
        toml::Value::Integer(_) if integral => toml::Value::Integer(value as i64),
        toml::Value::Integer(_) => return Err(bad(format!("holds an integer, and {value} is not one"))),
        other => return Err(bad(format!("holds a {}, not a number", other.type_str()))),
    };
    Ok(())
}

fn join(at: &str, key: &str) -> String {
    if at.is_empty() {
        key.to_owned()
    } else {
        format!("{at}.{key}")
    }
}

/// `base` with each `(key, value)` set, deserialised and validated again.
pub fn scenario_with(base: &Scenario, sets: &[(&str, f64)]) -> Result<Scenario, SweepError> {
    let shown = || sets.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ");
    let point_err = |reason: String| SweepError::Point { point: shown(), reason };
    let mut value = toml::Value::try_from(base).map_err(|e| point_err(format!("cannot represent the scenario: {e}")))?;
    for (key, v) in sets {
        set_number(&mut value, key, *v)?;
    }
    let mut s = Scenario::deserialize(value).map_err(|e| point_err(e.to_string()))?;
    // The mission read from a file is not part of the TOML value.
    s.mission.clone_from(&base.mission);
    s.validate().map_err(|(key, reason)| point_err(format!("`{key}` {reason}")))?;
    Ok(s)
}

pub(crate) fn point_name(axes: &[Axis], values: &[f64]) -> String {
    axes.iter().zip(values).map(|(a, v)| format!("{} = {v}", a.name())).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_ranges_values_and_shared_keys() {
        let a = Axis::parse("disturbance[0].lift_n=100..200:50").unwrap();
        assert_eq!(a.keys, ["disturbance[0].lift_n"]);
        assert_eq!(a.values, [100.0, 150.0, 200.0]);
        let tenths = Axis::parse("x=0..1:0.1").unwrap();
        assert_eq!(tenths.values.len(), 11, "rounding does not lose the end");
        assert_eq!(Axis::parse("seed=3").unwrap().values, [3.0]);
        let shared = Axis::parse("a.b,c[1]=1..2:1").unwrap();
        assert_eq!(shared.keys, ["a.b", "c[1]"]);
        for bad in ["x", "x=1..2", "x=2..1:1", "x=1..2:0", "x=a..2:1", "=1", "x=nan"] {
            assert!(Axis::parse(bad).is_err(), "{bad} should be refused");
        }
    }

    #[test]
    fn the_grid_is_the_cartesian_product() {
        let axes = [
            Axis { keys: vec!["a".into()], values: vec![1.0, 2.0] },
            Axis { keys: vec!["b".into()], values: vec![10.0, 20.0, 30.0] },
        ];
        let g = grid(&axes);
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], [1.0, 10.0]);
        assert_eq!(g[2], [1.0, 30.0]);
        assert_eq!(g[5], [2.0, 30.0]);
    }

    #[test]
    fn keys_set_numbers_and_bad_keys_are_named() {
        let mut v: toml::Value = toml::from_str("seed = 1\n[initial]\nxi = 0.0\n[[morph]]\nend_s = 40.0\n").unwrap();
        set_number(&mut v, "initial.xi", 0.5).unwrap();
        set_number(&mut v, "morph[0].end_s", 30.0).unwrap();
        set_number(&mut v, "morph.0.end_s", 31.0).unwrap();
        set_number(&mut v, "seed", 7.0).unwrap();
        assert_eq!(v["initial"]["xi"].as_float(), Some(0.5));
        assert_eq!(v["morph"][0]["end_s"].as_float(), Some(31.0));
        assert_eq!(v["seed"].as_integer(), Some(7));
        for (key, says) in [
            ("morph[3].end_s", "`morph` has 1 entries, no [3]"),
            ("nope.x", "no `nope`"),
            ("seed", "not one"),
            ("initial.xi[0]", "not an array"),
            ("morph[x].end_s", "not an index"),
        ] {
            let value = if key == "seed" { 1.5 } else { 1.0 };
            let err = set_number(&mut v, key, value).unwrap_err().to_string();
            assert!(err.contains(key) && err.contains(says), "{key}: {err}");
        }
    }
}
