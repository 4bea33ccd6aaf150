//! floatsim's Python module (`floatsim._floatsim`): thin glue that converts Python values and
//! calls the floatsim crate; the Python package (`python/floatsim/`) builds the API on it.
//!
//! Every entry point runs inside [`guard`]: a Rust panic becomes `floatsim.InternalError`, never
//! a `PanicException` or an abort.

use std::path::Path;

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

mod model;
mod simulation;
mod stack;
mod workflows;

pyo3::create_exception!(
    floatsim,
    Error,
    PyException,
    "Any floatsim error; the message is the one the CLI prints."
);
pyo3::create_exception!(
    floatsim,
    ConfigError,
    Error,
    "A run config's key or value, a stack expression, a model or a scene floatsim refuses."
);
pyo3::create_exception!(
    floatsim,
    CommandError,
    Error,
    "A controller's command floatsim cannot take (its length, a NaN)."
);
pyo3::create_exception!(
    floatsim,
    RunError,
    Error,
    "A run that failed or was stopped, or files that cannot be written or read."
);
pyo3::create_exception!(
    floatsim,
    ModelError,
    Error,
    "A query of the controller's model floatsim cannot answer (a body name, q's length)."
);
pyo3::create_exception!(
    floatsim,
    InternalError,
    Error,
    "A defect in floatsim (a Rust panic, caught): please report it with the message."
);
pyo3::create_exception!(
    floatsim,
    ThreadError,
    Error,
    "A Simulation used from another thread than the one that made it (MuJoCo's rendering context is bound to it)."
);

/// Runs `f`, turning a panic into `floatsim.InternalError` with its message.
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let why = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(InternalError::new_err(format!(
                "floatsim defect (caught panic): {why}"
            )))
        }
    }
}

/// An error as the CLI words it (the chain of causes, as anyhow prints them with `{:#}`).
pub(crate) fn words(e: &(dyn std::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(c) = source {
        let c_text = c.to_string();
        if !s.contains(&c_text) {
            s.push_str(": ");
            s.push_str(&c_text);
        }
        source = c.source();
    }
    s
}

pub(crate) fn config_error(e: &(dyn std::error::Error + 'static)) -> PyErr {
    ConfigError::new_err(words(e))
}

pub(crate) fn run_error(e: &(dyn std::error::Error + 'static)) -> PyErr {
    RunError::new_err(words(e))
}

/// A Python value (a run config's) as a TOML value; None is "not set" (skipped by the caller).
fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract().map_err(|_| {
            ConfigError::new_err(format!("invalid value for '{key}': {v} is too large"))
        })?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(toml_table(d, key)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(
            items
                .iter()
                .map(|x| toml_value(key, x))
                .collect::<PyResult<_>>()?,
        ));
    }
    // numpy arrays and scalars, pathlib paths: as Python would print or list them.
    if v.hasattr("tolist")? {
        return toml_value(key, &v.call_method0("tolist")?);
    }
    if v.hasattr("__fspath__")? {
        return Ok(toml::Value::String(
            v.call_method0("__fspath__")?.extract()?,
        ));
    }
    Err(ConfigError::new_err(format!(
        "invalid value for '{key}': a {} is not a number, string, bool, list or dict",
        v.get_type().name()?
    )))
}

fn toml_table(d: &Bound<'_, PyDict>, parent: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            ConfigError::new_err(format!(
                "run config keys are strings; got {k} in '{parent}'"
            ))
        })?;
        if v.is_none() {
            continue;
        }
        let value = toml_value(&key, &v)?;
        t.insert(key, value);
    }
    Ok(t)
}

/// A run config given as a dict and keyword arguments, as TOML text, and the keys set.
pub(crate) fn config_text(
    config: Option<&Bound<'_, PyDict>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let mut t = toml::Table::new();
    for d in [config, kwargs].into_iter().flatten() {
        t.extend(toml_table(d, "")?);
    }
    Ok(toml::to_string(&t).map_err(|e| ConfigError::new_err(e.to_string()))?)
}

/// The run config's scenario, checked as `floatsim run --config` checks a file; paths are
/// relative to the working directory.
pub(crate) fn scenario_of(
    text: &str,
) -> PyResult<(floatsim::config::scenario::Scenario, Vec<String>)> {
    let here = std::env::current_dir().map_err(|e| run_error(&e))?;
    let (s, keys) =
        floatsim::config::options::config_from_text(text, Path::new("<keyword arguments>"), &here)
            .map_err(|e| config_error(&e))?;
    s.validate().map_err(|e| config_error(&e))?;
    Ok((s, keys))
}

/// The TOML text of a file (config.toml, a sweep spec) as JSON, for Python < 3.11 (no tomllib).
#[pyfunction]
fn _toml_to_json(text: &str) -> PyResult<String> {
    guard(|| {
        let v: toml::Value = toml::from_str(text).map_err(|e| RunError::new_err(e.to_string()))?;
        serde_json::to_string(&v).map_err(|e| RunError::new_err(e.to_string()))
    })
}

/// The effective run config (every key, defaults filled in) of a config, as TOML text.
#[pyfunction]
#[pyo3(signature = (config=None, **kwargs))]
fn _config_toml(
    config: Option<&Bound<'_, PyDict>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    guard(|| {
        let (s, _) = scenario_of(&config_text(config, kwargs)?)?;
        Ok(s.to_toml())
    })
}

/// For `floatsim.bench`: the median wall time of one MuJoCo step of the default scene [µs]
/// (`floatsim bench`'s `physics_step`), `samples` times.
#[pyfunction]
fn _bench_physics_step(py: Python<'_>, samples: usize) -> PyResult<f64> {
    guard(|| {
        py.detach(|| {
            let mut w = floatsim::runs::bench::Workloads::new().map_err(|e| crate::words(&e))?;
            Ok::<_, String>(
                floatsim::runs::bench::time(samples.max(10), || w.physics_step()).median_us,
            )
        })
        .map_err(RunError::new_err)
    })
}

/// The floatsim crate's version and build, as `plan.json` records them.
#[pyfunction]
fn _version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

#[pymodule]
fn _floatsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("CommandError", py.get_type::<CommandError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("ThreadError", py.get_type::<ThreadError>())?;
    m.add_function(wrap_pyfunction!(_toml_to_json, m)?)?;
    m.add_function(wrap_pyfunction!(_config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(_version, m)?)?;
    m.add_function(wrap_pyfunction!(_bench_physics_step, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::_run, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::_reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::_sweep, m)?)?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<simulation::Observation>()?;
    m.add_class::<simulation::Command>()?;
    m.add_class::<stack::Stack>()?;
    m.add_class::<model::Model>()?;
    Ok(())
}
