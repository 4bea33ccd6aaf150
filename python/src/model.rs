//! `sim.model`: the controller's model at any q — A(q), body Jacobians, J_s, self-distances —
//! through floatsim's own `ControllerModel`.

use numpy::{PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use send_wrapper::SendWrapper;

use floatsim::runs::controller_model::ControllerModel;

use crate::{guard, ModelError, ThreadError};

/// The controller's model (its own MuJoCo copy of the robot); q is MuJoCo's qpos (nq: the base
/// position, its quaternion w x y z, then the joints), as `Simulation.commanded_qpos` gives it.
#[pyclass(module = "floatsim", name = "Model")]
pub struct Model {
    inner: SendWrapper<ControllerModel>,
    joints: Vec<String>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Model {
    pub fn new(inner: ControllerModel) -> Self {
        let hinges = &inner.robot().hinges;
        let joints = hinges.iter().map(|h| h.name.clone()).collect();
        let lower = hinges.iter().map(|h| h.range.0).collect();
        let upper = hinges.iter().map(|h| h.range.1).collect();
        Model {
            inner: SendWrapper::new(inner),
            joints,
            lower,
            upper,
        }
    }

    fn model(&mut self) -> PyResult<&mut ControllerModel> {
        if !self.inner.valid() {
            return Err(ThreadError::new_err(
                "this Model belongs to another thread (MuJoCo's data is bound to the thread that made the Simulation)",
            ));
        }
        Ok(&mut self.inner)
    }
}

fn vector(what: &str, v: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    v.as_slice()
        .map(|s| s.to_vec())
        .map_err(|_| ModelError::new_err(format!("{what} must be a contiguous 1-D array")))
}

fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect();
    PyArray2::from_vec2(py, &rows).expect("rows of one length")
}

fn query(e: floatsim::runs::controller_model::ModelQueryError) -> PyErr {
    ModelError::new_err(crate::words(&e))
}

#[pymethods]
impl Model {
    /// nq (MuJoCo's qpos length).
    #[getter]
    fn nq(&mut self) -> PyResult<usize> {
        Ok(self.model()?.nq())
    }

    /// nv (MuJoCo's qvel length: the base twist, then the joints).
    #[getter]
    fn nv(&mut self) -> PyResult<usize> {
        Ok(self.model()?.nv())
    }

    /// The joints (hinges) in the order of q, qdot and commands.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.joints.clone()
    }

    /// The joints' lower position limits [rad] (n, `joints` order; -inf for a continuous hinge).
    #[getter]
    fn joint_lower<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        numpy::PyArray1::from_slice(py, &self.lower)
    }

    /// The joints' upper position limits [rad].
    #[getter]
    fn joint_upper<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        numpy::PyArray1::from_slice(py, &self.upper)
    }

    /// The bodies, in model order (names for `jacobian`).
    #[getter]
    fn bodies(&mut self) -> PyResult<Vec<String>> {
        Ok(self.model()?.bodies())
    }

    /// The on-board camera's intrinsics: width, height, fx, fy, cx, cy [px].
    #[getter]
    fn camera<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = *self.model()?.camera();
        let d = PyDict::new(py);
        d.set_item("width", c.width)?;
        d.set_item("height", c.height)?;
        d.set_item("fx", c.fx)?;
        d.set_item("fy", c.fy)?;
        d.set_item("cx", c.cx)?;
        d.set_item("cy", c.cy)?;
        Ok(d)
    }

    /// A(q), the centroidal momentum matrix (6 × nv, paper eq. 6): h = A q̇, linear rows then
    /// angular rows about the CoM, world axes.
    fn cmm<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let q = vector("q", &q)?;
            let a = self
                .model()?
                .centroidal_momentum_matrix(&q)
                .map_err(query)?;
            Ok(matrix(py, &a))
        })
    }

    /// The Jacobian of `body` (6 × nv): its origin's linear velocity, then its angular
    /// velocity, world axes.
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        body: &str,
        q: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let q = vector("q", &q)?;
            let j = self.model()?.jacobian(body, &q).map_err(query)?;
            Ok(matrix(py, &j))
        })
    }

    /// J_s (8 × nv, paper eq. 5) at the features [px] (4 × 2, or 8), with their depths [m]
    /// (None: the desired ones), in pixels: `J_s @ qdot` is the features' velocity [px/s].
    #[pyo3(signature = (q, features, depths=None))]
    fn feature_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
        features: &Bound<'py, PyAny>,
        depths: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let q = vector("q", &q)?;
            if features.is_none() {
                return Err(ModelError::new_err(
                    "features is None (lost this tick): J_s takes the four features [px] (4 × 2)",
                ));
            }
            let np = py.import("numpy")?;
            let flat: Vec<f64> = np
                .call_method1(
                    "ravel",
                    (np.call_method1("asarray", (features, "float64"))?,),
                )?
                .call_method0("tolist")?
                .extract()?;
            let depths = depths.as_ref().map(|d| vector("depths", d)).transpose()?;
            let j = self
                .model()?
                .feature_jacobian(&q, &flat, depths.as_deref())
                .map_err(query)?;
            Ok(matrix(py, &j))
        })
    }

    /// The distance [m] of every pair of links SCA and the ground truth monitor (negative:
    /// overlapping), by pair name "A|B".
    fn self_distances<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let q = vector("q", &q)?;
            let d = PyDict::new(py);
            for (name, dist) in self.model()?.self_distances(&q).map_err(query)? {
                d.set_item(name, dist)?;
            }
            Ok(d)
        })
    }
}
