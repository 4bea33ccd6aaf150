//! Reproduce: the paper's four stacks and the two with self-collision avoidance, on the defaults,
//! in parallel, and one report comparing them.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

use crate::report::run_dir::RunDir;
use crate::scene::SelfCollision;
use crate::sim::experiment::{run_experiment, ExperimentError, Outcome};
use crate::sim::scenario::Scenario;

/// A stack of the reproduction: its name, expression and self-collision mode when none is asked for.
#[derive(Debug, Clone, Copy)]
pub struct StackSpec {
    /// The name, the paper's where it has one (e.g. `S_VS-CMC`).
    pub name: &'static str,
    /// The stack expression.
    pub stack: &'static str,
    /// Its self-collision mode unless the command line or config sets one.
    pub self_collision: SelfCollision,
}

/// The paper's stacks (Sect. IV–V), with self-contacts reported but not pushing as in the
/// paper's Gazebo runs, then the paper's two CMC stacks with `SCA` and physical self-collisions.
pub const STACKS: [StackSpec; 6] = [
    StackSpec {
        name: "S_VS",
        stack: "VS << JOINTS",
        self_collision: SelfCollision::Detect,
    },
    StackSpec {
        name: "S_VS-CMC",
        stack: "VS << (CMC + JOINTS)",
        self_collision: SelfCollision::Detect,
    },
    StackSpec {
        name: "S_VS-P-CMC",
        stack: "(VS / P) << (CMC + JOINTS)",
        self_collision: SelfCollision::Detect,
    },
    StackSpec {
        name: "S_VS-CONT",
        stack: "VS << (CONT + JOINTS)",
        self_collision: SelfCollision::Detect,
    },
    StackSpec {
        name: "S_VS-CMC-SCA",
        stack: "VS << (CMC + JOINTS + SCA)",
        self_collision: SelfCollision::Physical,
    },
    StackSpec {
        name: "S_VS-P-CMC-SCA",
        stack: "(VS / P) << (CMC + JOINTS + SCA)",
        self_collision: SelfCollision::Physical,
    },
];

/// The scenario of each stack: `base` with the stack, and the stack's self-collision mode unless
/// `base` sets one.
pub fn scenarios(base: &Scenario) -> Vec<(&'static str, Scenario)> {
    STACKS
        .iter()
        .map(|s| {
            (
                s.name,
                Scenario {
                    stack: s.stack.to_string(),
                    self_collision: Some(base.self_collision.unwrap_or(s.self_collision)),
                    ..base.clone()
                },
            )
        })
        .collect()
}

/// One finished stack of a reproduction.
#[derive(Debug, Clone)]
pub struct StackRun {
    /// The paper's name, e.g. `S_VS-CMC`.
    pub name: String,
    /// Its outcome, or why it failed.
    pub outcome: Result<Outcome, String>,
}

/// Runs each `(name, scenario)` of `runs` into `dir/<name>`, on `threads` worker threads (each
/// run single-threaded, so the results do not depend on `threads`).
pub fn reproduce(
    runs: &[(&str, Scenario)],
    dir: &RunDir,
    threads: usize,
    interrupt: &AtomicBool,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<Vec<StackRun>, ExperimentError> {
    let mut dirs = Vec::new();
    for (name, _) in runs {
        dirs.push(RunDir::create(&dir.file(name))?);
    }
    let next = Mutex::new(0usize);
    let results: Mutex<BTreeMap<usize, StackRun>> = Mutex::new(BTreeMap::new());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1).min(runs.len()) {
            s.spawn(|| loop {
                let i = {
                    let mut n = next.lock().unwrap_or_else(|p| p.into_inner());
                    let i = *n;
                    *n += 1;
                    i
                };
                if i >= runs.len() {
                    break;
                }
                let (name, scenario) = &runs[i];
                let outcome =
                    run_experiment(scenario.clone(), &dirs[i], interrupt, |t| progress(name, t))
                        .map_err(|e| e.to_string());
                results.lock().unwrap_or_else(|p| p.into_inner()).insert(
                    i,
                    StackRun {
                        name: name.to_string(),
                        outcome,
                    },
                );
            });
        }
    });
    Ok(results
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .into_values()
        .collect())
}

/// `{"runs": {"S_VS": {...}, ...}}` for the top of a reproduction directory.
pub fn combined_summary(runs: &[StackRun]) -> String {
    let mut map = serde_json::Map::new();
    for r in runs {
        let v = match &r.outcome {
            Ok(o) => serde_json::to_value(&o.summary).expect("serializes"),
            Err(e) => serde_json::json!({ "error": e }),
        };
        map.insert(r.name.clone(), v);
    }
    serde_json::to_string_pretty(&serde_json::json!({ "runs": map })).expect("serializes") + "\n"
}

/// Whether `path` looks like a reproduction directory.
pub fn is_reproduction(path: &Path) -> bool {
    STACKS
        .iter()
        .all(|s| path.join(s.name).join("summary.json").exists())
}

/// Writes the comparison: the torso yaw of all stacks (Fig. 6), `report.html` and `report.md`.
pub fn write_report(
    dir: &RunDir,
    runs: &[StackRun],
    wall_s: f64,
    threads: usize,
) -> Result<(), crate::report::atomic::WriteError> {
    use crate::report::plots::{draw, palette, Figure, Series};
    let limit = runs
        .iter()
        .find_map(|r| r.outcome.as_ref().ok())
        .map_or(f64::NAN, |o| o.torso_limit);
    let series: Vec<Series> = runs
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok().map(|o| (&r.name, &o.trace)))
        .enumerate()
        .filter_map(|(i, (n, t))| {
            let (measured, _) = t.joint(crate::robot::coman::TORSO_YAW)?;
            Some(Series {
                label: n.clone(),
                x: &t.time,
                y: measured.to_vec(),
                color: palette(i),
                dashed: false,
            })
        })
        .collect();
    draw(
        &dir.file("torso_yaw_all.png"),
        &Figure {
            title: "torso yaw (WaistYaw, measured) of all stacks".into(),
            x_label: "time [s]",
            y_label: "[rad]".into(),
            series,
            hlines: vec![
                (limit, format!("limit ±{limit} rad")),
                (-limit, String::new()),
            ],
            log_y: false,
        },
    )?;
    let distances: Vec<Series> = runs
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok().map(|o| (&r.name, &o.trace)))
        .enumerate()
        .map(|(i, (n, t))| Series {
            label: n.clone(),
            x: &t.time,
            y: t.measured_min_self_distance_mm.clone(),
            color: palette(i),
            dashed: false,
        })
        .collect();
    let safety = runs
        .iter()
        .find_map(|r| r.outcome.as_ref().ok())
        .map_or(f64::NAN, |o| o.safety_distance_mm);
    draw(
        &dir.file("self_distance_all.png"),
        &Figure {
            title: "nearest pair of links, in the physics (ground truth)".into(),
            x_label: "time [s]",
            y_label: "distance [mm]".into(),
            series: distances,
            hlines: vec![
                (safety, format!("SCA safety distance {safety} mm")),
                (0.0, "contact".into()),
            ],
            log_y: false,
        },
    )?;
    let entries: Vec<crate::report::page::Entry> = runs
        .iter()
        .map(|r| crate::report::page::Entry {
            name: &r.name,
            summary: r
                .outcome
                .as_ref()
                .map(|o| &o.summary)
                .map_err(|e| e.as_str()),
            realtime_factor: r.outcome.as_ref().ok().map(|o| o.timing.realtime_factor),
        })
        .collect();
    let notes = vec![format!(
        "All {} runs took {wall_s:.1} s of wall time on {threads} threads. Each run's parameters are in its config.toml (repeat one with `floatsim run --config <dir>/config.toml`).",
        runs.len()
    )];
    crate::report::page::write(dir.path(), &entries, &notes)
}
