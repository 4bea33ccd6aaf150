//! Central finite differences on the configuration manifold, the shared check of every Jacobian.

use nalgebra::DVector;

use crate::mujoco::{Model, MujocoError};

/// `(f(q ⊕ h·q̇) − f(q ⊖ h·q̇)) / 2h`, perturbing with `mj_integratePos` so the base quaternion
/// stays on its manifold: the directional derivative of `f` along `q̇` (MuJoCo's velocity convention).
pub fn directional_derivative(
    model: &Model,
    q: &[f64],
    qdot: &[f64],
    h: f64,
    f: impl Fn(&[f64]) -> DVector<f64>,
) -> Result<DVector<f64>, MujocoError> {
    let mut plus = q.to_vec();
    model.integrate_pos(&mut plus, qdot, h)?;
    let mut minus = q.to_vec();
    model.integrate_pos(&mut minus, qdot, -h)?;
    Ok((f(&plus) - f(&minus)) / (2.0 * h))
}

/// The unit velocity along dof `k` (length nv).
pub fn unit_velocity(nv: usize, k: usize) -> Vec<f64> {
    let mut v = vec![0.0; nv];
    v[k] = 1.0;
    v
}
