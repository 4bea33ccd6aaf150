//! The Slurm engine: one job array, each task running a chunk of the plan with
//! `floatsim sweep run-one DIR --index $SLURM_ARRAY_TASK_ID`; nothing but the binary and a
//! shared directory is needed on the nodes.

use std::path::Path;

use crate::sweep::arrays::JobArray;
use crate::sweep::engine::Plan;
use crate::sweep::sbatch_value::{quoted, Place};

/// Options of the submission.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` (Slurm's format, e.g. `00:30:00`).
    pub time: Option<String>,
}

/// The sbatch script of job array `array` of the sweep in `dir` (absolute), run by the binary
/// `exe`; every value in it quoted for its place, or refused naming it (see [`quoted`]).
pub fn script(
    dir: &Path,
    exe: &Path,
    plan: &Plan,
    o: &SlurmOptions,
    array: &JobArray,
) -> Result<String, String> {
    let dir_text = text("--out", dir)?;
    let mut s = String::from("#!/bin/bash\n");
    s.push_str("#SBATCH --job-name=floatsim-sweep\n");
    s.push_str(&format!("#SBATCH --array={array}\n"));
    s.push_str("#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n");
    s.push_str(&format!(
        "#SBATCH --output={}\n",
        quoted(
            "--out",
            &dir_text,
            Place::OutputIn {
                pattern: "slurm/%A_%a.out"
            }
        )?
    ));
    if let Some(p) = &o.partition {
        s.push_str(&format!(
            "#SBATCH --partition={}\n",
            quoted("--partition", p, Place::Directive)?
        ));
    }
    if let Some(t) = &o.time {
        s.push_str(&format!(
            "#SBATCH --time={}\n",
            quoted("--time", t, Place::Directive)?
        ));
    }
    s.push_str(&format!(
        "# {} runs, {} per array task; a task skips the runs that are already complete.\n",
        plan.runs.len(),
        plan.chunk
    ));
    s.push_str(&format!(
        "exec {} sweep run-one {} --index \"$(({} + SLURM_ARRAY_TASK_ID))\"\n",
        quoted(
            "the floatsim binary",
            &text("the floatsim binary", exe)?,
            Place::Shell
        )?,
        quoted("--out", &dir_text, Place::Shell)?,
        array.offset
    ));
    Ok(s)
}

/// A path as the script must carry it: exactly, so never through `display()`'s lossy form.
fn text(what: &str, path: &Path) -> Result<String, String> {
    path.to_str().map(str::to_string).ok_or_else(|| {
        format!(
            "{what} '{}' is not UTF-8: sweep.sbatch could not name it exactly",
            path.display()
        )
    })
}

/// Options as given on the command line, checked: Slurm would take anything and fail later.
pub fn check(o: &SlurmOptions) -> Result<(), String> {
    if let Some(p) = &o.partition {
        if p.is_empty()
            || !p
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
        {
            return Err(format!(
                "--partition '{p}': letters, digits, '_', '-' and '.' only"
            ));
        }
    }
    if let Some(t) = &o.time {
        if t.is_empty()
            || !t
                .chars()
                .all(|c| c.is_ascii_digit() || c == ':' || c == '-')
        {
            return Err(format!(
                "--time '{t}': Slurm's time format, e.g. 30, 00:30:00 or 1-00:00:00"
            ));
        }
    }
    Ok(())
}
