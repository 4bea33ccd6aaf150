//! `Simulation`: a run stepped from Python, one control tick per `step`, with the user's
//! command in the loop; `finish` writes the run directory as `floatsim run` does.
//!
//! Threads: MuJoCo's data and the OSMesa context are bound to the thread that made them, so a
//! Simulation keeps its engine in a [`SendWrapper`] and raises `floatsim.ThreadError` when
//! called from another thread (rather than running the loop on a thread of its own, which
//! would cost a hand-off per tick). The GIL is released while the loop runs physics and
//! rendering, so other Python threads go on meanwhile.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use send_wrapper::SendWrapper;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::control::command_source::TickRecord;
use floatsim::control::context::Observation as StackObservation;
use floatsim::control::error::ControlError;
use floatsim::control::user::JointCommand;
use floatsim::mujoco::ObjectKind;
use floatsim::runs::caller::Handed;
use floatsim::runs::controller_model::ControllerModel;
use floatsim::runs::stepped::SteppedRun;

use crate::model::Model;
use crate::{
    config_error, config_text, guard, run_error, scenario_of, CommandError, RunError, ThreadError,
};

/// Every reset gets its own number: a Stack knows which episode it commands.
static EPISODES: AtomicU64 = AtomicU64::new(1);

/// The engine of one episode (thread-bound).
struct Engine {
    run: SteppedRun,
    /// The physics robot's base body and its first qpos index.
    base: floatsim::mujoco::BodyId,
    base_qpos: usize,
    n: usize,
    nv: usize,
}

/// One control tick's observation: what a controller may use.
#[pyclass(module = "floatsim", frozen)]
pub struct Observation {
    /// Simulated time [s].
    #[pyo3(get)]
    pub(crate) t: f64,
    q: Vec<f64>,
    qdot: Vec<f64>,
    features_px: Option<[f64; 8]>,
    depths: Option<[f64; 4]>,
    desired_px: [f64; 8],
    image: Option<Py<PyArray3<u8>>>,
    image_t: Option<f64>,
    pub(crate) commanded_qpos: Vec<f64>,
    pub(crate) stack_observation: StackObservation,
    pub(crate) scenario: Arc<Scenario>,
    pub(crate) episode: u64,
}

impl Observation {
    pub(crate) fn joint_positions(&self) -> &[f64] {
        &self.q
    }
    pub(crate) fn joint_velocities(&self) -> &[f64] {
        &self.qdot
    }
    pub(crate) fn features_px(&self) -> Option<[f64; 8]> {
        self.features_px
    }
    pub(crate) fn desired(&self) -> [f64; 8] {
        self.desired_px
    }
}

fn points<'py>(py: Python<'py>, p: &[f64; 8]) -> Bound<'py, PyArray2<f64>> {
    PyArray1::from_slice(py, p)
        .reshape([4, 2])
        .expect("8 numbers are 4 × 2")
}

#[pymethods]
impl Observation {
    /// The joint encoders' positions [rad], in `model.joints` order.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.q)
    }
    /// The joint encoders' velocities [rad/s].
    #[getter]
    fn qdot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.qdot)
    }
    /// The four features that reached the controller (4 × 2, u right and v down [px]), or
    /// None while they are lost.
    #[getter]
    fn features<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.features_px.as_ref().map(|p| points(py, p))
    }
    /// The features' depths [m] (4), or None while they are lost.
    #[getter]
    fn feature_depths<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.depths.as_ref().map(|d| PyArray1::from_slice(py, d))
    }
    /// The desired features s_d (4 × 2 [px]).
    #[getter]
    fn desired_features<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points(py, &self.desired_px)
    }
    /// The last camera frame (H × W × 3 uint8, RGB, from the top row; read-only, shared by the
    /// observations until the next frame), or None before the first.
    #[getter]
    fn image<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray3<u8>>> {
        self.image.as_ref().map(|i| i.bind(py).clone())
    }
    /// When the last frame was rendered [s].
    #[getter]
    fn image_t(&self) -> Option<f64> {
        self.image_t
    }
    /// The mean distance of the features to the desired ones [px] (NaN while lost).
    #[getter]
    fn visual_error(&self) -> f64 {
        visual_error(self.features_px.as_ref(), &self.desired_px)
    }
    /// The controller model's commanded configuration (MuJoCo's qpos, nq), for `sim.model`.
    #[getter]
    fn commanded_qpos<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.commanded_qpos)
    }
    fn __repr__(&self) -> String {
        format!(
            "Observation(t={}, visual_error={:.3} px, features={})",
            self.t,
            self.visual_error(),
            if self.features_px.is_some() {
                "seen"
            } else {
                "lost"
            }
        )
    }
}

pub(crate) fn visual_error(f: Option<&[f64; 8]>, d: &[f64; 8]) -> f64 {
    match f {
        Some(f) => {
            (0..4)
                .map(|k| (f[2 * k] - d[2 * k]).hypot(f[2 * k + 1] - d[2 * k + 1]))
                .sum::<f64>()
                / 4.0
        }
        None => f64::NAN,
    }
}

/// A command of floatsim's own stack, from `Stack.command(obs)`: its q̇* (nv) and what its
/// levels reported.
#[pyclass(module = "floatsim", frozen)]
pub struct Command {
    pub(crate) qdot: Vec<f64>,
    pub(crate) record: Option<TickRecord>,
    pub(crate) failed: Mutex<Option<ControlError>>,
    /// The stack expression that commanded it.
    #[pyo3(get)]
    pub(crate) stack: String,
    pub(crate) episode: u64,
}

#[pymethods]
impl Command {
    /// q̇* (nv: the base twist, then the joints) [m/s, rad/s].
    #[getter]
    fn qdot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.qdot)
    }
    /// How each level was solved ("fast", "active-set", "clarabel", …; "hold" after a QP failure).
    #[getter]
    fn status(&self) -> Vec<String> {
        match &self.record {
            Some(r) => r.status.iter().map(|s| s.to_string()).collect(),
            None => vec!["hold".into()],
        }
    }
}

/// A run stepped from Python with your controller in the loop.
#[pyclass(module = "floatsim", subclass)]
pub struct Simulation {
    engine: Option<SendWrapper<Engine>>,
    model: Option<Py<Model>>,
    scenario: Arc<Scenario>,
    /// The stack the run is reported as, when the config names one (then every command must
    /// come from a `Stack` of it).
    declared_stack: Option<String>,
    episode: u64,
    image: Option<(f64, Py<PyArray3<u8>>)>,
    last: Option<Py<Observation>>,
    fresh: bool,
}

impl Simulation {
    fn engine(&mut self) -> PyResult<&mut Engine> {
        match &mut self.engine {
            None => Err(RunError::new_err(
                "this Simulation was finished; call reset() for a new run",
            )),
            Some(e) if !e.valid() => Err(ThreadError::new_err(
                "this Simulation belongs to the thread that made it (MuJoCo's rendering context is bound to it); call it from that thread",
            )),
            Some(e) => Ok(e),
        }
    }

    fn build(&mut self, py: Python<'_>) -> PyResult<()> {
        let setup = Setup::new((*self.scenario).clone()).map_err(|e| config_error(&e))?;
        let (name, levels) = match &self.declared_stack {
            Some(_) => (setup.stack.to_string(), setup.stack.levels.len()),
            None => ("Python controller".to_string(), 1),
        };
        let model = ControllerModel::of(&setup).map_err(|e| config_error(&e))?;
        let (base, base_qpos) = (setup.robot.base, setup.robot.base_qpos);
        let n = setup.robot.hinges.len();
        let nv = setup.physics_model.nv();
        let run = SteppedRun::new(setup, name, levels).map_err(|e| run_error(&e))?;
        // Dropped here, on its own thread: an old engine never outlives its context elsewhere.
        self.engine = Some(SendWrapper::new(Engine {
            run,
            base,
            base_qpos,
            n,
            nv,
        }));
        self.model = Some(Py::new(py, Model::new(model))?);
        self.episode = EPISODES.fetch_add(1, Ordering::Relaxed);
        self.image = None;
        self.fresh = true;
        self.observe(py)?;
        Ok(())
    }

    fn observe(&mut self, py: Python<'_>) -> PyResult<Py<Observation>> {
        let episode = self.episode;
        let scenario = self.scenario.clone();
        let cached = self.image.as_ref().map(|(t0, _)| *t0);
        let engine = self.engine()?;
        let input = engine.run.input();
        let features_px = input.features_px.map(|p| {
            let mut out = [0.0; 8];
            for (k, q) in p.iter().enumerate() {
                out[2 * k] = q.u;
                out[2 * k + 1] = q.v;
            }
            out
        });
        let mut desired_px = [0.0; 8];
        for (k, q) in input.desired_px.iter().enumerate() {
            desired_px[2 * k] = q.u;
            desired_px[2 * k + 1] = q.v;
        }
        // A new frame is copied once; the observations until the next one share it.
        let frame = input.frame.map(|f| {
            let fresh = (cached != Some(f.time)).then(|| {
                (
                    f.image.width() as usize,
                    f.image.height() as usize,
                    f.image.as_raw().clone(),
                )
            });
            (f.time, fresh)
        });
        let obs_q = input.q.to_vec();
        let obs_qdot = input.qdot.to_vec();
        let stack_observation = input.observation.clone();
        let depths = stack_observation.features.map(|f| f.depths);
        let commanded_qpos = engine.run.cosim().source().configuration().qpos().to_vec();
        let t = input.t;
        let image = match frame {
            None => None,
            Some((ft, fresh)) => {
                if let Some((w, h, bytes)) = fresh {
                    let a = PyArray1::from_vec(py, bytes)
                        .reshape([h, w, 3])
                        .expect("w·h·3 bytes");
                    a.readwrite().make_nonwriteable();
                    self.image = Some((ft, a.unbind()));
                }
                self.image.as_ref().map(|(t0, a)| (*t0, a.clone_ref(py)))
            }
        };
        let obs = Observation {
            t,
            q: obs_q,
            qdot: obs_qdot,
            features_px,
            depths,
            desired_px,
            image_t: image.as_ref().map(|(t, _)| *t),
            image: image.map(|(_, a)| a),
            commanded_qpos,
            stack_observation,
            scenario,
            episode,
        };
        let obs = Py::new(py, obs)?;
        self.last = Some(obs.clone_ref(py));
        Ok(obs)
    }

    fn handed(
        &self,
        py: Python<'_>,
        command: Option<&Bound<'_, PyAny>>,
        position: Option<&Bound<'_, PyAny>>,
        n: usize,
        nv: usize,
    ) -> PyResult<Handed> {
        let values = |v: &Bound<'_, PyAny>, what: &str| -> PyResult<Vec<f64>> {
            // The common case first, without a call into numpy: a float64 vector.
            if let Ok(a) = v.extract::<numpy::PyReadonlyArray1<'_, f64>>() {
                if let Ok(s) = a.as_slice() {
                    return Ok(s.to_vec());
                }
            }
            let np = py.import("numpy")?;
            let a = np.call_method1("asarray", (v, "float64")).map_err(|_| {
                CommandError::new_err(format!(
                    "the {what} command must be numbers (an array of {n})"
                ))
            })?;
            let ndim: usize = a.getattr("ndim")?.extract()?;
            if ndim != 1 {
                let shape: Vec<usize> = a.getattr("shape")?.extract()?;
                return Err(CommandError::new_err(format!(
                    "the {what} command has shape {shape:?}; it takes a 1-D array of {n} (or {nv} velocities with the base twist first)"
                )));
            }
            Ok(a.call_method0("tolist")?.extract()?)
        };
        let checked = |c: JointCommand| -> PyResult<JointCommand> {
            c.check(n, nv)
                .map_err(|e| CommandError::new_err(crate::words(&e)))?;
            Ok(c)
        };
        match (command, position) {
            (Some(_), Some(_)) => Err(CommandError::new_err(
                "give a velocity command or a position command, not both",
            )),
            (None, None) => Err(CommandError::new_err(
                "step() takes a command: joint velocities (step(qdot)), a Stack's command, or joint positions (step(position=q))",
            )),
            (None, Some(p)) => {
                self.refuse_if_declared("a position command")?;
                Ok(Handed::Command(checked(JointCommand::Position(values(p, "position")?))?, None))
            }
            (Some(c), None) => {
                if let Ok(cmd) = c.cast::<Command>() {
                    let cmd = cmd.get();
                    if cmd.episode != self.episode {
                        return Err(CommandError::new_err(
                            "this command was computed for another episode (before a reset, or for another Simulation)",
                        ));
                    }
                    if let Some(d) = &self.declared_stack {
                        if cmd.stack != *d && !self.same_stack(&cmd.stack, d) {
                            return Err(CommandError::new_err(format!(
                                "this Simulation reports the stack `{d}` (its config's `stack`); the command comes from `{}`",
                                cmd.stack
                            )));
                        }
                    }
                    if let Some(e) = cmd.failed.lock().unwrap_or_else(|p| p.into_inner()).take() {
                        return Ok(Handed::Failed(e));
                    }
                    return Ok(Handed::Command(
                        JointCommand::Velocity(cmd.qdot.clone()),
                        cmd.record.clone(),
                    ));
                }
                self.refuse_if_declared("a velocity array")?;
                Ok(Handed::Command(checked(JointCommand::Velocity(values(c, "velocity")?))?, None))
            }
        }
    }

    fn same_stack(&self, a: &str, b: &str) -> bool {
        let parse = |s: &str| {
            floatsim::control::stack::Stack::parse(s, &floatsim::control::controller::vocabulary())
                .map(|s| s.to_string())
                .ok()
        };
        parse(a).is_some() && parse(a) == parse(b)
    }

    fn refuse_if_declared(&self, what: &str) -> PyResult<()> {
        match &self.declared_stack {
            Some(d) => Err(CommandError::new_err(format!(
                "this Simulation reports the stack `{d}` (its config's `stack`), so its commands come from floatsim.Stack(\"{d}\"), not {what}; leave `stack` out to report your own controller"
            ))),
            None => Ok(()),
        }
    }
}

#[pymethods]
impl Simulation {
    /// A run of the config's keys (a dict and/or keyword arguments, as in a run's
    /// config.toml: `robot`, `self_collision`, `seed`, `duration`, the camera disturbances, …),
    /// at its first control tick.
    #[new]
    #[pyo3(signature = (config=None, **kwargs))]
    fn new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyDict>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        guard(|| {
            let (scenario, keys) = scenario_of(&config_text(config, kwargs)?)?;
            if scenario.reorient.is_some() {
                return Err(crate::ConfigError::new_err(
                    "a Simulation does not run a reorientation's cyclic motions (`reorient`): use floatsim.run(...) or `floatsim reorient`",
                ));
            }
            if scenario.controller_exec.is_some() {
                return Err(crate::ConfigError::new_err(
                    "a Simulation is stepped by your Python controller; `controller_exec` runs a process in its place: use floatsim.run(controller_exec=...)",
                ));
            }
            let declared_stack = keys
                .iter()
                .any(|k| k == "stack")
                .then(|| scenario.stack.clone());
            let mut sim = Simulation {
                engine: None,
                model: None,
                scenario: Arc::new(scenario),
                declared_stack,
                episode: 0,
                image: None,
                last: None,
                fresh: false,
            };
            sim.build(py)?;
            Ok(sim)
        })
    }

    /// Starts the run again from t = 0 (with `seed`, if given, for every random disturbance)
    /// and returns the first observation.
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<u64>) -> PyResult<Py<Observation>> {
        guard(|| {
            if let Some(s) = seed {
                if s != self.scenario.seed {
                    let mut sc = (*self.scenario).clone();
                    sc.seed = s;
                    self.scenario = Arc::new(sc);
                    self.fresh = false;
                }
            }
            if !(self.fresh && self.engine.as_ref().is_some_and(|e| e.valid())) {
                if let Some(e) = &self.engine {
                    if !e.valid() {
                        return Err(ThreadError::new_err(
                            "this Simulation belongs to the thread that made it (MuJoCo's rendering context is bound to it); call it from that thread",
                        ));
                    }
                }
                self.engine = None;
                self.build(py)?;
            }
            self.fresh = false;
            Ok(self.last.as_ref().expect("built").clone_ref(py))
        })
    }

    /// One control tick under `qdot` (n joint velocities [rad/s], or nv with the base twist
    /// first), a `Stack`'s command, or `position` (n joint positions [rad], the servos'
    /// references); runs to the next control tick and returns its observation.
    #[pyo3(signature = (qdot=None, *, position=None))]
    fn step(
        &mut self,
        py: Python<'_>,
        qdot: Option<&Bound<'_, PyAny>>,
        position: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<Observation>> {
        guard(|| {
            let (n, nv) = {
                let e = self.engine()?;
                (e.n, e.nv)
            };
            if self.engine()?.run.is_over() {
                let e = self.engine()?;
                let s = e.run.cosim().summary();
                let why = s.stopped_early.clone().map_or_else(
                    || format!("its duration ran out at t = {} s", s.sim_time_s),
                    |w| format!("it stopped early: {w}"),
                );
                return Err(RunError::new_err(format!(
                    "the run is over ({why}); call finish() to write its directory, or reset()"
                )));
            }
            let handed = self.handed(py, qdot, position, n, nv)?;
            self.fresh = false;
            self.engine()?;
            let engine = self.engine.as_mut().expect("checked by engine()");
            let stepped = py.detach(move || engine.run.step(handed).map_err(|e| crate::words(&e)));
            stepped.map_err(RunError::new_err)?;
            self.observe(py)
        })
    }

    /// For `floatsim.bench`: `ticks` control ticks under the constant velocity command
    /// `qdot`, looped in Rust (no Python between ticks), to time what a Python round trip adds.
    fn _step_native(&mut self, py: Python<'_>, qdot: Vec<f64>, ticks: usize) -> PyResult<usize> {
        guard(|| {
            let (n, nv) = {
                let e = self.engine()?;
                (e.n, e.nv)
            };
            let command = JointCommand::Velocity(qdot);
            command
                .check(n, nv)
                .map_err(|e| CommandError::new_err(crate::words(&e)))?;
            self.fresh = false;
            let engine = self.engine.as_mut().expect("checked by engine()");
            let done = py.detach(move || {
                let mut done = 0;
                while done < ticks && !engine.run.is_over() {
                    engine
                        .run
                        .step(Handed::Command(command.clone(), None))
                        .map_err(|e| crate::words(&e))?;
                    done += 1;
                }
                Ok::<_, String>(done)
            });
            let done = done.map_err(RunError::new_err)?;
            self.observe(py)?;
            Ok(done)
        })
    }

    /// Whether the run is over (its duration ran out, or the physics or the controller stopped it).
    #[getter]
    fn done(&mut self) -> PyResult<bool> {
        Ok(self.engine()?.run.is_over())
    }

    /// Whether the run stopped before its duration (and why), else None.
    #[getter]
    fn stopped_early(&mut self) -> PyResult<Option<String>> {
        Ok(self.engine()?.run.cosim().summary().stopped_early.clone())
    }

    /// The last observation.
    #[getter]
    fn observation(&self, py: Python<'_>) -> Option<Py<Observation>> {
        self.last.as_ref().map(|o| o.clone_ref(py))
    }

    /// Simulated time [s].
    #[getter]
    fn t(&mut self) -> PyResult<f64> {
        Ok(self.engine()?.run.cosim().time())
    }

    /// The controller's model (its own MuJoCo copy of the robot): A(q), Jacobians, J_s,
    /// self-distances.
    #[getter]
    fn model(&self, py: Python<'_>) -> Option<Py<Model>> {
        self.model.as_ref().map(|m| m.clone_ref(py))
    }

    /// The commanded configuration on the controller's model (MuJoCo's qpos, nq).
    #[getter]
    fn commanded_qpos<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let e = self.engine()?;
        Ok(PyArray1::from_slice(
            py,
            e.run.cosim().source().configuration().qpos(),
        ))
    }

    /// The run config in effect (every key), as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let json = serde_json::to_string(
            &toml::Value::try_from(&*self.scenario)
                .map_err(|e| RunError::new_err(e.to_string()))?,
        )
        .map_err(|e| RunError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (json,))
    }

    /// MuJoCo's ground truth now: the base pose (position [m], quaternion w x y z), the
    /// robot's momentum (linear [kg·m/s], angular about the CoM [kg·m²/s], world axes), the
    /// physics qpos and qvel, and the contacts (geom pairs with their distance [m]).
    #[getter]
    fn ground_truth<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.engine()?;
        let data = e.run.cosim().physics();
        let q = data.qpos();
        let b = e.base_qpos;
        let h = floatsim::robot::centroidal::subtree_momentum(data, e.base);
        let d = PyDict::new(py);
        d.set_item("base_position", PyArray1::from_slice(py, &q[b..b + 3]))?;
        d.set_item(
            "base_quaternion",
            PyArray1::from_slice(py, &q[b + 3..b + 7]),
        )?;
        d.set_item(
            "linear_momentum",
            PyArray1::from_slice(py, &h.as_slice()[..3]),
        )?;
        d.set_item(
            "angular_momentum",
            PyArray1::from_slice(py, &h.as_slice()[3..]),
        )?;
        d.set_item("qpos", PyArray1::from_slice(py, q))?;
        d.set_item("qvel", PyArray1::from_slice(py, data.qvel()))?;
        let geoms = data.model().names(ObjectKind::Geom);
        let name = |g: usize| geoms.get(g).cloned().unwrap_or_else(|| format!("geom {g}"));
        let contacts: Vec<(String, String, f64)> = data
            .contacts()
            .into_iter()
            .map(|c| (name(c.geom1), name(c.geom2), c.dist))
            .collect();
        d.set_item("contacts", contacts)?;
        Ok(d)
    }

    /// The summary so far (the figures of summary.json), as a dict.
    #[getter]
    fn summary<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let e = self.engine()?;
        let json = floatsim::runs::experiment::summary_json(e.run.cosim().summary());
        py.import("json")?.call_method1("loads", (json,))
    }

    /// Ends the run (marked interrupted if before its duration) and writes its directory
    /// into `out` (new or empty; default runs/<name>-NNN), report included; returns its path.
    #[pyo3(signature = (out=None))]
    fn finish(&mut self, py: Python<'_>, out: Option<std::path::PathBuf>) -> PyResult<String> {
        guard(|| {
            let dir = self
                .engine()?
                .run
                .directory(out.as_deref())
                .map_err(|e| run_error(&e))?;
            let path = dir.path().display().to_string();
            let engine = self.engine.take().expect("checked by engine()");
            let written = py.detach(move || {
                engine
                    .take()
                    .run
                    .finish(&dir)
                    .map(|_| ())
                    .map_err(|e| crate::words(&e))
            });
            written.map_err(RunError::new_err)?;
            Ok(path)
        })
    }
}

impl Drop for Simulation {
    fn drop(&mut self) {
        // On another thread (Python's garbage collector may run anywhere) the engine cannot
        // be freed: MuJoCo's context is bound to its thread. It is left, not freed wrongly.
        if let Some(e) = self.engine.take() {
            if !e.valid() {
                std::mem::forget(e);
            }
        }
    }
}
