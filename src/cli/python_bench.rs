//! `floatsim bench`'s Python part: the package's own ratios (`python -m floatsim.bench`),
//! measured in its process when `import floatsim` works.

use std::process::Command;

/// The interpreter: `$FLOATSIM_PYTHON`, else `python3` on the PATH (a venv's when active).
fn interpreter() -> String {
    std::env::var("FLOATSIM_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// The package's figures as JSON, or why there are none.
pub fn measure() -> Result<serde_json::Value, String> {
    let python = interpreter();
    let importable = Command::new(&python)
        .args(["-c", "import floatsim"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !importable {
        return Err(format!(
            "not measured: `{python} -c \"import floatsim\"` fails (install the package: python3 -m venv .venv && .venv/bin/pip install ./python, then FLOATSIM_PYTHON=.venv/bin/python floatsim bench; see the README's Python section)"
        ));
    }
    let o = Command::new(&python)
        .args(["-m", "floatsim.bench", "--json"])
        .output()
        .map_err(|e| format!("not measured: {python} -m floatsim.bench: {e}"))?;
    if !o.status.success() {
        return Err(format!(
            "not measured: {python} -m floatsim.bench failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        ));
    }
    serde_json::from_slice(&o.stdout)
        .map_err(|e| format!("not measured: {python} -m floatsim.bench printed no JSON: {e}"))
}

/// Its lines of the table, in the words of `python -m floatsim.bench`.
pub fn print(m: &Result<serde_json::Value, String>) -> anyhow::Result<()> {
    match m {
        Ok(v) => {
            let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
            super::outln!(
                "python controller: a tick's round trip is {:.1} % of a physics step (medians)",
                100.0 * f("python_round_trip_over_physics_step")
            );
            super::outln!(
                "python-stepped Stack run: {:.2}× the CLI run's wall time ({} s simulated, files {})",
                f("python_stack_run_over_cli_run"),
                f("duration_s"),
                if v["python_stack_run_files_identical"].as_bool() == Some(true) {
                    "identical"
                } else {
                    "DIFFERENT"
                }
            );
        }
        Err(why) => super::outln!("python: {why}"),
    }
    Ok(())
}
