//! Reproduce: the paper's four stacks and the two with self-collision avoidance, on the defaults,
//! in parallel, and one report comparing them.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

use crate::config::scenario::Scenario;
use crate::report::outcome::Outcome;
use crate::report::run_dir::RunDir;
use crate::runs::experiment::{run_experiment, ExperimentError};
use crate::scene::SelfCollision;

/// A stack of the reproduction: its name, expression and self-collision mode when none is asked for.
#[derive(Debug, Clone, Copy)]
pub struct StackSpec {
    /// The name, the paper's where it has one (e.g. `S_VS-CMC`).
    pub name: &'static str,
    /// The stack expression.
    pub stack: &'static str,
    /// Its self-collision mode unless the command line or config sets one.
    pub self_collision: SelfCollision,
    /// What it adds, in a few words (the README's table).
    pub meaning: &'static str,
}

/// The paper's stacks (Sect. IV–V), with self-contacts reported but not pushing as in the
/// paper's Gazebo runs, then the paper's two CMC stacks with `SCA` and physical self-collisions.
pub const STACKS: [StackSpec; 6] = [
    StackSpec {
        name: "S_VS",
        stack: "VS << JOINTS",
        self_collision: SelfCollision::Detect,
        meaning: "visual servo, joint limits",
    },
    StackSpec {
        name: "S_VS-CMC",
        stack: "VS << (CMC + JOINTS)",
        self_collision: SelfCollision::Detect,
        meaning: "+ centroidal momentum conservation A(q) q̇ = 0",
    },
    StackSpec {
        name: "S_VS-P-CMC",
        stack: "(VS / P) << (CMC + JOINTS)",
        self_collision: SelfCollision::Detect,
        meaning: "+ postural task in the null space",
    },
    StackSpec {
        name: "S_VS-CONT",
        stack: "VS << (CONT + JOINTS)",
        self_collision: SelfCollision::Detect,
        meaning: "feet held by a foot restraint",
    },
    StackSpec {
        name: "S_VS-CMC-SCA",
        stack: "VS << (CMC + JOINTS + SCA)",
        self_collision: SelfCollision::Physical,
        meaning: "+ self-collision avoidance, links that push",
    },
    StackSpec {
        name: "S_VS-P-CMC-SCA",
        stack: "(VS / P) << (CMC + JOINTS + SCA)",
        self_collision: SelfCollision::Physical,
        meaning: "postural stack with SCA, links that push",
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
    /// Its directory relative to the reproduction's, with a trailing slash.
    pub dir: String,
    /// Its outcome, or why it failed.
    pub outcome: Result<Outcome, String>,
}

/// What `reproduce` says about each stack as it goes.
#[derive(Debug, Clone, Copy)]
pub enum Progress {
    /// A worker took it from the queue.
    Started,
    /// Simulated time reached [s].
    At(f64),
    /// Done (or failed), after this many seconds of its own wall time (queue time excluded).
    Finished(f64),
}

/// Runs each `(name, scenario)` of `runs` into `dir/<name>`, on `threads` worker threads (each
/// run single-threaded, so the results do not depend on `threads`).
pub fn reproduce(
    runs: &[(&str, Scenario)],
    dir: &RunDir,
    threads: usize,
    interrupt: &AtomicBool,
    progress: &(dyn Fn(&str, Progress) + Sync),
) -> Result<Vec<StackRun>, ExperimentError> {
    let mut dirs = Vec::new();
    for (name, _) in runs {
        dirs.push(dir.create_part(name)?);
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
                progress(name, Progress::Started);
                let started = std::time::Instant::now();
                let outcome = run_experiment(scenario.clone(), &dirs[i], interrupt, |t| {
                    progress(name, Progress::At(t))
                })
                .map_err(|e| e.to_string());
                progress(name, Progress::Finished(started.elapsed().as_secs_f64()));
                results.lock().unwrap_or_else(|p| p.into_inner()).insert(
                    i,
                    StackRun {
                        name: name.to_string(),
                        dir: format!("{name}/"),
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
    let limit = runs
        .iter()
        .find_map(|r| r.outcome.as_ref().ok())
        .map_or(f64::NAN, |o| o.torso_limit);
    let safety = runs
        .iter()
        .find_map(|r| r.outcome.as_ref().ok())
        .map_or(f64::NAN, |o| o.safety_distance_mm);
    let compared: Vec<(&str, &crate::report::trace::Trace)> = runs
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok().map(|o| (r.name.as_str(), &o.trace)))
        .collect();
    let reported = runs
        .iter()
        .find_map(|r| r.outcome.as_ref().ok())
        .and_then(|o| o.reported_joint.clone());
    let figures = crate::report::figures::comparison_figures(
        dir.path(),
        &compared,
        reported.as_deref(),
        limit,
        safety,
    )?;
    crate::report::plots::write_manifest(dir.path(), &figures)?;
    let entries: Vec<crate::report::page::Entry> = runs
        .iter()
        .map(|r| crate::report::page::Entry {
            name: &r.name,
            dir: &r.dir,
            outcome: r.outcome.as_ref().map_err(|e| e.as_str()),
        })
        .collect();
    let notes = vec![format!(
        "The paper's four stacks (self-contacts reported, as in its Gazebo runs) and its two CMC stacks with self-collision avoidance (SCA) and physical self-contacts. \
         All {} runs took {wall_s:.1} s of wall time on {threads} threads.",
        runs.len()
    )];
    dir.write("results.md", results_table(runs).as_bytes())?;
    crate::report::page::write(
        dir.path(),
        &crate::report::page::Page {
            title: "floatsim: reproduction of Mingo Hoffman & Paolillo (ICRA 2021)",
            entries: &entries,
            comparison: &figures,
            notes: &notes,
            provenance: &crate::report::provenance::Provenance::here(),
        },
    )
}

/// The README's results table ("What you get"), from a reproduction's summaries: physics
/// figures only, which are the same on every machine (speed is in `floatsim bench`).
pub fn results_table(runs: &[StackRun]) -> String {
    let mut out = String::from("| stack | meaning | outcome on the defaults |\n|---|---|---|\n");
    for r in runs {
        let spec = STACKS.iter().find(|s| s.name == r.name);
        let (stack, meaning) = spec.map_or(("?", ""), |s| (s.stack, s.meaning));
        let outcome = match &r.outcome {
            Err(e) => format!("failed: {e}"),
            Ok(o) => {
                use crate::report::metrics::*;
                let s = &o.summary;
                let mut parts = vec![crate::report::verdict::Verdict::of(o).to_string()];
                let converged = match s.converged_at_s {
                    Some(_) => format!("below 2 px from {}", CONVERGED_AT.with_unit(s)),
                    None => "never below 2 px".into(),
                };
                parts.push(format!(
                    "error {} → {}, {converged}",
                    INITIAL_VISUAL_ERROR.text(s),
                    FINAL_VISUAL_ERROR.with_unit(s)
                ));
                parts.push(format!(
                    "base yaw commanded {} / measured {}",
                    FINAL_BASE_YAW_COMMANDED.with_unit(s),
                    FINAL_BASE_YAW_MEASURED.with_unit(s)
                ));
                parts.push(format!(
                    "camera {} from its goal orientation",
                    CAMERA_GOAL_ORIENTATION.with_unit(s)
                ));
                parts.push(format!(
                    "max torso yaw / limit {}",
                    MAX_TORSO_YAW_RATIO.text(s)
                ));
                if s.feet_drift_mm.is_some() {
                    parts.push(format!("feet drift {}", FEET_DRIFT.with_unit(s)));
                }
                // Self-contact pairs are named `A|B`: escaped, they stay in their cell.
                parts.join("; ").replace('|', "\\|")
            }
        };
        out.push_str(&format!(
            "| `{} = {}` | {} | {} |\n",
            r.name, stack, meaning, outcome
        ));
    }
    out
}
