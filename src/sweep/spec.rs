//! A sweep spec (TOML): a base run config, axes over any run parameter (lists or ranges), as a
//! grid or as seeded random samples, and repeats with different seeds; expanded into runs.
//!
//! The seed rule: repeat r of every point runs with seed `s₀ + r` (`s₀` the base's `seed`, 0 if
//! unset). The points share their seeds — common random numbers, so that a difference between
//! two points is not a difference of noise draws — and the repeats of one point are independent
//! draws. No two runs of a sweep have the same effective config: a spec that would make two
//! (a list with a value twice, `seed` as an axis with `repeats` > 1, an axis that another key
//! overrides) is refused, naming the runs; random sampling draws distinct points.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::config::scenario::Scenario;

/// The most runs one sweep expands to.
pub const MAX_RUNS: usize = 100_000;

/// Why a spec cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// Reading it.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// What is wrong, and where.
    #[error("sweep spec '{}': {message}", path.display())]
    Invalid {
        /// The spec.
        path: PathBuf,
        /// The key or run, and why.
        message: String,
    },
}

/// How the axes are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Every combination of the axes' values.
    #[default]
    Grid,
    /// `samples` points drawn with `seed`: a list's values uniformly, a range uniformly in it.
    Random,
}

impl Mode {
    /// Whether this is [`Mode::Grid`] (a plan leaves it out then, as plans before it did).
    pub fn is_grid(&self) -> bool {
        *self == Mode::Grid
    }
}

/// `[sampling]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sampling {
    /// Grid or random.
    pub mode: Mode,
    /// Points drawn (random).
    pub samples: usize,
    /// Seed of the draws (random).
    pub seed: u64,
}

/// A spec as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    #[serde(default)]
    base: toml::Table,
    #[serde(default)]
    axes: toml::Table,
    #[serde(default)]
    sampling: Sampling,
    #[serde(default = "one")]
    repeats: u64,
}

fn one() -> u64 {
    1
}

/// One axis: a parameter and what it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The run parameter (a key of a run config; `group.key` for nested ones).
    pub key: String,
    /// Its values on a grid (a list, or `steps` values from `from` to `to`).
    pub values: Vec<toml::Value>,
    /// A range to draw from in random mode.
    pub range: Option<(f64, f64)>,
    /// Whether the parameter takes whole numbers (a range then expands to, and draws, integers).
    pub integer: bool,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannedRun {
    /// Its index, from 0.
    pub index: usize,
    /// Its directory under `runs/`: the index and the values.
    pub name: String,
    /// The swept values, by key, and the seed.
    pub params: Vec<(String, toml::Value)>,
    /// Hash of its effective config (`config.toml`): a complete run with this hash is skipped.
    pub hash: String,
    /// The run.
    #[serde(skip)]
    pub scenario: Scenario,
}

/// A spec, expanded.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The axes, in the spec's order (TOML keys sorted).
    pub axes: Vec<Axis>,
    /// Seeds per point.
    pub repeats: u64,
    /// How the points were chosen.
    pub sampling: Mode,
    /// The runs.
    pub runs: Vec<PlannedRun>,
}

/// FNV-1a, 64 bits, as 16 hex digits: a stable hash of a config's text.
pub fn config_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

fn shown(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A name that is safe as a directory: letters, digits, `.`, `-`, `=`, `_`.
fn safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || ".-=_".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Sets `key` (possibly `group.key`) of `table` to `value`.
fn set(table: &mut toml::Table, key: &str, value: toml::Value) {
    match key.split_once('.') {
        Some((group, rest)) => {
            let inner = table
                .entry(group.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(t) = inner {
                set(t, rest, value);
            }
        }
        None => {
            table.insert(key.to_string(), value);
        }
    }
}

/// The keys a run config has (`group.key` for nested tables).
pub fn parameter_keys() -> Vec<String> {
    let mut out = Vec::new();
    let d = toml::Table::try_from(Scenario::default()).expect("serializes");
    for (k, v) in d {
        match v {
            toml::Value::Table(t) => out.extend(t.keys().map(|i| format!("{k}.{i}"))),
            _ => out.push(k),
        }
    }
    for k in [
        "log_rate",
        "goal_camera_pose",
        "scene",
        "mjcf",
        "controller_mjcf",
        "robot",
        "controller_robot",
        "self_collision",
    ] {
        if !out.iter().any(|o| o == k) {
            out.push(k.into());
        }
    }
    out.sort();
    out
}

impl Sweep {
    /// Reads and expands `path`.
    pub fn read(path: &Path) -> Result<Self, SpecError> {
        let text = crate::input::read_text(path, "sweep spec", crate::input::CONFIG_BYTES)?;
        Self::parse(&text, path)
    }

    /// Expands the spec `text` (read from `path`, which relative paths are relative to): its
    /// axes, their points, a run per point and repeat; then every run's effective config is
    /// built as its run would build it ([`crate::sweep::preflight`]), so that a spec with a run
    /// that cannot run is refused before anything is written.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SpecError> {
        let invalid = |message: String| SpecError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let spec: SpecFile = toml::from_str(text).map_err(|e| invalid(e.to_string()))?;
        let axes = spec_axes(&spec).map_err(invalid)?;
        let points = spec_points(&spec, &axes).map_err(invalid)?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let mut runs = Vec::with_capacity(points.len() * spec.repeats as usize);
        for point in &points {
            for r in 0..spec.repeats {
                runs.push(planned_run(&spec, &axes, point, r, runs.len(), dir).map_err(invalid)?);
            }
        }
        refuse_duplicates(&runs).map_err(invalid)?;
        crate::sweep::preflight::check(&runs).map_err(invalid)?;
        Ok(Sweep {
            axes,
            repeats: spec.repeats,
            sampling: spec.sampling.mode,
            runs,
        })
    }
}

/// The spec's axes, each key a run parameter, and its repeats checked.
fn spec_axes(spec: &SpecFile) -> Result<Vec<Axis>, String> {
    let keys = parameter_keys();
    let mut axes = Vec::new();
    for (key, v) in &spec.axes {
        if !keys.contains(key) {
            return Err(format!(
                "[axes] {key}: not a run parameter; the parameters are: {}",
                keys.join(", ")
            ));
        }
        axes.push(axis(key, v, integer_parameter(key)).map_err(|m| format!("[axes] {key}: {m}"))?);
    }
    if spec.repeats > 1 && axes.iter().any(|a| a.key == "seed") {
        return Err(format!(
            "[axes] seed with repeats = {}: repeat r runs with seed + r, so the seeds of neighbouring points would overlap (0, 1 and 1, 2) and one config would count as two samples; sweep seed as an axis with repeats = 1, or use repeats alone",
            spec.repeats
        ));
    }
    if spec.repeats == 0 || spec.repeats > 1000 {
        return Err(format!("repeats = {}: between 1 and 1000", spec.repeats));
    }
    Ok(axes)
}

/// The points of the axes: every combination (grid) or the draws (random), at most
/// [`MAX_RUNS`] runs with the repeats.
fn spec_points(spec: &SpecFile, axes: &[Axis]) -> Result<Vec<Vec<toml::Value>>, String> {
    let points: Vec<Vec<toml::Value>> = match spec.sampling.mode {
        Mode::Grid => {
            let mut points = vec![Vec::new()];
            for a in axes {
                let mut next = Vec::new();
                for p in &points {
                    for v in &a.values {
                        let mut q = p.clone();
                        q.push(v.clone());
                        next.push(q);
                        if next.len() > MAX_RUNS {
                            return Err(format!("the grid has more than {MAX_RUNS} points"));
                        }
                    }
                }
                points = next;
            }
            points
        }
        Mode::Random => {
            if spec.sampling.samples == 0 || spec.sampling.samples > MAX_RUNS {
                return Err(format!(
                    "[sampling] samples = {}: random sampling needs 1 to {MAX_RUNS} samples",
                    spec.sampling.samples
                ));
            }
            random_points(axes, spec.sampling)?
        }
    };
    if points.len() as u64 * spec.repeats > MAX_RUNS as u64 {
        return Err(format!("more than {MAX_RUNS} runs"));
    }
    Ok(points)
}

/// Run `index`: the base with `point`'s values and repeat `r`'s seed, its config parsed and
/// its numbers checked (paths relative to `dir`), named by its index and values.
fn planned_run(
    spec: &SpecFile,
    axes: &[Axis],
    point: &[toml::Value],
    r: u64,
    index: usize,
    dir: &Path,
) -> Result<PlannedRun, String> {
    let mut table = spec.base.clone();
    let mut params = Vec::new();
    for (a, v) in axes.iter().zip(point) {
        set(&mut table, &a.key, v.clone());
        params.push((a.key.clone(), v.clone()));
    }
    if spec.repeats > 1 {
        let base_seed = table.get("seed").and_then(|s| s.as_integer()).unwrap_or(0);
        let seed = base_seed + r as i64;
        table.insert("seed".into(), toml::Value::Integer(seed));
        params.push(("seed".into(), toml::Value::Integer(seed)));
    }
    let text = toml::to_string(&table).map_err(|e| format!("run {index}: {e}"))?;
    let mut scenario = Scenario::from_toml(&text)
        .map_err(|e| format!("run {index} ({}): {e}", describe(&params)))?;
    crate::config::options::resolve_paths(&mut scenario, dir).map_err(|e| e.to_string())?;
    scenario
        .validate()
        .map_err(|e| format!("run {index} ({}): {e}", describe(&params)))?;
    // The config its run writes, so that the planned hash is the run's.
    let scenario = scenario.effective();
    let mut name = format!("{index:04}");
    for (k, v) in &params {
        name.push_str(&format!(
            "-{}={}",
            k.rsplit('.').next().unwrap_or(k),
            shown(v)
        ));
    }
    let mut name = safe(&name);
    name.truncate(120);
    Ok(PlannedRun {
        index,
        name,
        hash: config_hash(&scenario.to_toml()),
        params,
        scenario,
    })
}

/// `sampling.samples` distinct points drawn with `sampling.seed`: a range uniformly, a list's
/// values uniformly; a point drawn twice is drawn again (two equal points would be one config
/// counted as two samples).
fn random_points(axes: &[Axis], sampling: Sampling) -> Result<Vec<Vec<toml::Value>>, String> {
    // Only list axes can repeat a point: their combinations bound how many distinct ones exist.
    let combinations = axes
        .iter()
        .filter(|a| a.range.is_none())
        .try_fold(1usize, |n, a| n.checked_mul(a.values.len()));
    let all_lists = axes.iter().all(|a| a.range.is_none());
    if let (true, Some(n)) = (all_lists, combinations) {
        if sampling.samples > n {
            return Err(format!(
                "[sampling] samples = {}: the list axes have only {n} distinct combinations; draw at most {n}, or use mode = \"grid\" for all of them",
                sampling.samples
            ));
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(sampling.seed);
    let mut points: Vec<Vec<toml::Value>> = Vec::with_capacity(sampling.samples);
    let mut seen = std::collections::HashSet::new();
    let mut draws = 0usize;
    while points.len() < sampling.samples {
        draws += 1;
        if draws > 1000 * sampling.samples.max(1) {
            return Err(format!(
                "[sampling] samples = {}: only {} distinct points found in {} draws",
                sampling.samples,
                points.len(),
                draws - 1
            ));
        }
        let point: Vec<toml::Value> = axes
            .iter()
            .map(|a| match a.range {
                Some((lo, hi)) if a.integer => {
                    toml::Value::Integer(rng.gen_range(lo as i64..=hi as i64))
                }
                Some((lo, hi)) => toml::Value::Float(rng.gen_range(lo..=hi)),
                None => a.values[rng.gen_range(0..a.values.len())].clone(),
            })
            .collect();
        if seen.insert(toml::Value::Array(point.clone()).to_string()) {
            points.push(point);
        }
    }
    Ok(points)
}

/// The first two runs with the same effective config, named.
fn refuse_duplicates(runs: &[PlannedRun]) -> Result<(), String> {
    let mut first: std::collections::HashMap<&str, &PlannedRun> = std::collections::HashMap::new();
    for r in runs {
        if let Some(earlier) = first.insert(&r.hash, r) {
            return Err(format!(
                "runs {} ({}) and {} ({}) have the same effective config, so they would count as two samples of one run: remove the repeated value (a list with a value twice, or an axis that another key of the config overrides)",
                earlier.index,
                describe(&earlier.params),
                r.index,
                describe(&r.params)
            ));
        }
    }
    Ok(())
}

/// The swept values of a run, as its errors name them: `key = value, …`.
pub fn describe(params: &[(String, toml::Value)]) -> String {
    params
        .iter()
        .map(|(k, v)| format!("{k} = {}", shown(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Whether run parameter `key` (`group.key` for nested ones) takes whole numbers, as its
/// default value says.
fn integer_parameter(key: &str) -> bool {
    let d = toml::Value::try_from(Scenario::default()).expect("serializes");
    key.split('.')
        .try_fold(&d, |v, k| v.get(k))
        .is_some_and(|v| v.is_integer())
}

/// An axis from its spec value: a list, or `{ from, to, steps }`; `integer` if the parameter
/// takes whole numbers.
fn axis(key: &str, v: &toml::Value, integer: bool) -> Result<Axis, String> {
    match v {
        toml::Value::Array(values) if !values.is_empty() => {
            if integer {
                if let Some(bad) = values.iter().find(|v| !v.is_integer()) {
                    return Err(format!(
                        "{bad} in the list: '{key}' takes whole numbers, written without a decimal point (e.g. [0, 1, 2])"
                    ));
                }
            }
            Ok(Axis {
                key: key.into(),
                values: values.clone(),
                range: None,
                integer,
            })
        }
        toml::Value::Array(_) => Err("an empty list".into()),
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["from", "to", "steps"].contains(&k.as_str()) {
                    return Err(format!("unknown key '{k}' in a range (from, to, steps)"));
                }
            }
            let get = |k: &str| t.get(k).and_then(number);
            let (Some(from), Some(to)) = (get("from"), get("to")) else {
                return Err("a range needs numbers from and to".into());
            };
            if !(from.is_finite() && to.is_finite() && from < to) {
                return Err(format!(
                    "a range needs from < to, got from = {from}, to = {to}"
                ));
            }
            let steps = match t.get("steps") {
                None => 2,
                Some(s) => match s.as_integer() {
                    Some(n) if (2..=10_000).contains(&n) => n as usize,
                    _ => return Err(format!("steps = {s}: a whole number from 2 to 10000")),
                },
            };
            if integer {
                return integer_range(key, from, to, steps);
            }
            Ok(Axis {
                integer,
                key: key.into(),
                values: (0..steps)
                    .map(|i| {
                        let x = from + (to - from) * i as f64 / (steps - 1) as f64;
                        // Short decimals on the grid: 0.1 steps read 0.1, 0.2, not 0.30000000000000004.
                        toml::Value::Float((x * 1e9).round() / 1e9)
                    })
                    .collect(),
                range: Some((from, to)),
            })
        }
        other => Err(format!(
            "{other} is neither a list of values nor a range {{ from, to, steps }}"
        )),
    }
}

/// A range over a parameter that takes whole numbers: `steps` integers from `from` to `to`, or
/// refused when `from`, `to` or the step is not whole.
fn integer_range(key: &str, from: f64, to: f64, steps: usize) -> Result<Axis, String> {
    let whole = |x: f64| x.fract() == 0.0 && x.abs() < 9e15;
    if !whole(from) || !whole(to) {
        return Err(format!(
            "'{key}' takes whole numbers, and the range is from = {from}, to = {to}: give whole from and to"
        ));
    }
    let span = (to - from) as i64;
    let gaps = (steps - 1) as i64;
    if span % gaps != 0 {
        let fits: Vec<String> = (1..=span.min(10_000 - 1))
            .filter(|g| span % g == 0)
            .map(|g| (g + 1).to_string())
            .collect();
        return Err(format!(
            "'{key}' takes whole numbers, and from = {from} to = {to} in {steps} steps is not whole steps ({} apart); steps that fit: {}",
            span as f64 / gaps as f64,
            fits.join(", ")
        ));
    }
    let step = span / gaps;
    Ok(Axis {
        key: key.into(),
        values: (0..steps as i64)
            .map(|i| toml::Value::Integer(from as i64 + i * step))
            .collect(),
        range: Some((from, to)),
        integer: true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Sweep, String> {
        Sweep::parse(text, Path::new("spec.toml")).map_err(|e| e.to_string())
    }

    #[test]
    fn a_grid_is_every_combination_with_its_seeds() {
        let s = parse(
            "repeats = 2\n[base]\nduration = 1.0\n[axes]\nyaw_target = [0.6, 0.8]\ncamera_noise_sigma = { from = 0, to = 10, steps = 3 }\n",
        )
        .unwrap();
        assert_eq!(s.runs.len(), 2 * 3 * 2);
        assert_eq!(
            s.runs[0].name,
            "0000-camera_noise_sigma=0.0-yaw_target=0.6-seed=0"
        );
        assert_eq!(s.runs[8].scenario.camera_noise_sigma, 10.0);
        assert_eq!(s.runs[1].scenario.seed, 1);
        assert!(s.runs.iter().all(|r| r.scenario.duration == 1.0));
        let hashes: std::collections::BTreeSet<_> = s.runs.iter().map(|r| &r.hash).collect();
        assert_eq!(hashes.len(), s.runs.len(), "every run has its own config");
    }

    #[test]
    fn random_samples_repeat_with_their_seed() {
        let text = "[sampling]\nmode = \"random\"\nsamples = 5\nseed = 3\n[axes]\nvs_gain = { from = 0.1, to = 0.5 }\nstack = [\"VS << (CMC + JOINTS)\", \"(VS / P) << (CMC + JOINTS)\"]\n";
        let (a, b) = (parse(text).unwrap(), parse(text).unwrap());
        assert_eq!(a.runs.len(), 5);
        assert_eq!(a.runs, b.runs);
        assert!(a
            .runs
            .iter()
            .all(|r| (0.1..=0.5).contains(&r.scenario.vs_gain)));
        let other = parse(&text.replace("seed = 3", "seed = 4")).unwrap();
        assert_ne!(a.runs[0].scenario.vs_gain, other.runs[0].scenario.vs_gain);
    }

    #[test]
    fn unknown_parameters_and_bad_ranges_are_named() {
        let e = parse("[axes]\nvs_gian = [0.1]\n").unwrap_err();
        assert!(
            e.contains("[axes] vs_gian: not a run parameter; the parameters are: "),
            "{e}"
        );
        assert!(e.contains("vs_gain"), "{e}");
        let e = parse("[axes]\nvs_gain = { from = 0.5, to = 0.1 }\n").unwrap_err();
        assert!(
            e.contains("[axes] vs_gain: a range needs from < to, got from = 0.5, to = 0.1"),
            "{e}"
        );
        let e = parse("[axes]\nvs_gain = { from = 0.1, to = 0.5, steps = 1 }\n").unwrap_err();
        assert!(
            e.contains("steps = 1: a whole number from 2 to 10000"),
            "{e}"
        );
        let e = parse("[axes]\nvs_gain = [0.1, -3.0]\n").unwrap_err();
        assert!(
            e.contains("run 1 (vs_gain = -3.0): invalid value for 'vs_gain'"),
            "{e}"
        );
        let e = parse("[axes]\nvs_gain = []\n").unwrap_err();
        assert!(e.contains("an empty list"), "{e}");
        let e = parse("[sampling]\nmode = \"random\"\n[axes]\nvs_gain = [0.1]\n").unwrap_err();
        assert!(e.contains("random sampling needs 1 to"), "{e}");
        let e = parse("[base]\nduraton = 1.0\n").unwrap_err();
        assert!(e.contains("unknown field `duraton`"), "{e}");
    }

    #[test]
    fn an_integer_parameters_range_expands_to_integers_or_is_refused_naming_the_key() {
        let s = parse("[axes]\nseed = { from = 0, to = 49, steps = 50 }\n").unwrap();
        assert_eq!(s.runs.len(), 50);
        assert_eq!(s.runs[49].scenario.seed, 49);
        assert_eq!(s.runs[3].params[0].1, toml::Value::Integer(3));
        assert_eq!(s.runs[3].name, "0003-seed=3");
        let e = parse("[axes]\nseed = { from = 0, to = 10, steps = 4 }\n").unwrap_err();
        assert!(
            e.contains("[axes] seed: 'seed' takes whole numbers, and from = 0 to = 10 in 4 steps is not whole steps (3.3333333333333335 apart); steps that fit: 2, 3, 6, 11"),
            "{e}"
        );
        let e = parse("[axes]\nseed = { from = 0.5, to = 3 }\n").unwrap_err();
        assert!(e.contains("[axes] seed: 'seed' takes whole numbers"), "{e}");
        let e = parse("[axes]\nseed = [0, 1.0]\n").unwrap_err();
        assert!(
            e.contains("[axes] seed: 1.0 in the list: 'seed' takes whole numbers"),
            "{e}"
        );
        let r = parse(
            "[sampling]\nmode = \"random\"\nsamples = 5\n[axes]\nseed = { from = 0, to = 1000 }\n",
        )
        .unwrap();
        assert!(r.runs.iter().all(|r| r.params[0].1.is_integer()));
    }
}
