//! Configuration: the controller's own kinematic copy of the robot (its own MuJoCo Data).
//!
//! The controller never reads the simulator's state: it integrates its own commands into this
//! configuration and computes poses and Jacobians from it.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Isometry3, Vector3};

use crate::mujoco::{BodyId, Data, Model, MujocoError, ObjectId, SiteId};
use crate::robot::frames::isometry_from_mujoco;

/// In which axes a frame Jacobian's rows are expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axes {
    /// World axes: rows are (linear velocity of the frame origin, angular velocity), both in world coordinates.
    World,
    /// The frame's own axes: the same twist rotated into the frame (`ʰJ_h` of the paper).
    Local,
}

/// A frame on the robot whose pose and Jacobian tasks ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameRef {
    /// A body's frame.
    Body(BodyId),
    /// A site's frame.
    Site(SiteId),
}

/// The controller-side kinematic state `q` with its derived quantities.
pub struct Configuration {
    data: Data,
    jacp: Vec<f64>,
    jacr: Vec<f64>,
}

impl Configuration {
    /// A configuration of `model` at `qpos` (length nq), kinematics computed.
    pub fn new(model: Arc<Model>, qpos: &[f64]) -> Result<Self, MujocoError> {
        let nv = model.nv();
        let mut cfg = Configuration {
            data: Data::new(model),
            jacp: vec![0.0; 3 * nv],
            jacr: vec![0.0; 3 * nv],
        };
        cfg.set_qpos(qpos)?;
        Ok(cfg)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.data.model()
    }

    /// Generalized coordinates `q` (length nq).
    pub fn qpos(&self) -> &[f64] {
        self.data.qpos()
    }

    /// Sets `q` and recomputes what tasks need: body/site poses (`mj_kinematics`) and the
    /// CoM-based quantities (`mj_comPos`: subtree CoM, cinert, cdof). This is all the
    /// centroidal momentum matrix and the Jacobians read, so the dynamics pipeline is skipped.
    pub fn set_qpos(&mut self, qpos: &[f64]) -> Result<(), MujocoError> {
        let nq = self.model().nq();
        self.model().check_len("qpos", qpos.len(), nq)?;
        self.data.qpos_mut().copy_from_slice(qpos);
        self.update();
        Ok(())
    }

    /// `q ← q ⊕ q̇·dt` (`mj_integratePos`), then updates the kinematics.
    pub fn integrate(&mut self, qdot: &[f64], dt: f64) -> Result<(), MujocoError> {
        let model = self.data.model_arc().clone();
        model.integrate_pos(self.data.qpos_mut(), qdot, dt)?;
        self.update();
        Ok(())
    }

    fn update(&mut self) {
        self.data.kinematics();
        self.data.com_pos();
    }

    /// The underlying MuJoCo state (kinematics current).
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// World pose of a frame.
    pub fn pose(&self, frame: FrameRef) -> Isometry3<f64> {
        match frame {
            FrameRef::Body(b) => {
                let i = b.index();
                isometry_from_mujoco(&self.data.xpos()[3 * i..], &self.data.xmat()[9 * i..])
            }
            FrameRef::Site(s) => {
                let i = s.index();
                isometry_from_mujoco(
                    &self.data.site_xpos()[3 * i..],
                    &self.data.site_xmat()[9 * i..],
                )
            }
        }
    }

    /// Frame Jacobian (6 × nv): rows (linear velocity of the frame origin; angular velocity),
    /// in world or local axes, in MuJoCo's velocity convention.
    pub fn jacobian(&mut self, frame: FrameRef, axes: Axes) -> Result<DMatrix<f64>, MujocoError> {
        let mut j = DMatrix::zeros(6, self.model().nv());
        self.jacobian_into(frame, axes, &mut j)?;
        Ok(j)
    }

    /// As [`jacobian`](Self::jacobian), into `j` (6 × nv), allocating nothing.
    pub fn jacobian_into(
        &mut self,
        frame: FrameRef,
        axes: Axes,
        j: &mut DMatrix<f64>,
    ) -> Result<(), MujocoError> {
        let nv = self.model().nv();
        self.model().check_len("frame jacobian", j.len(), 6 * nv)?;
        match frame {
            FrameRef::Body(b) => self.data.jac_body(b, &mut self.jacp, &mut self.jacr)?,
            FrameRef::Site(s) => self.data.jac_site(s, &mut self.jacp, &mut self.jacr)?,
        }
        // In the frame's axes: rows Rᵀ J (R row-major in MuJoCo's xmat, so Rᵀ[r][k] = xmat[k][r]).
        let rotation = match (axes, frame) {
            (Axes::World, _) => None,
            (Axes::Local, FrameRef::Body(b)) => {
                Some(&self.data.xmat()[9 * b.index()..9 * b.index() + 9])
            }
            (Axes::Local, FrameRef::Site(s)) => {
                Some(&self.data.site_xmat()[9 * s.index()..9 * s.index() + 9])
            }
        };
        for c in 0..nv {
            let lin = [self.jacp[c], self.jacp[nv + c], self.jacp[2 * nv + c]];
            let ang = [self.jacr[c], self.jacr[nv + c], self.jacr[2 * nv + c]];
            for r in 0..3 {
                let (l, a) = match rotation {
                    None => (lin[r], ang[r]),
                    Some(m) => (
                        m[r] * lin[0] + m[3 + r] * lin[1] + m[6 + r] * lin[2],
                        m[r] * ang[0] + m[3 + r] * ang[1] + m[6 + r] * ang[2],
                    ),
                };
                j[(r, c)] = l;
                j[(r + 3, c)] = a;
            }
        }
        Ok(())
    }

    /// The world Jacobian of a point attached to `body` (given in world coordinates [m]) into
    /// `jacp`: 3 × nv row-major, the point's linear velocity [m/s] per unit q̇ (`mj_jac`).
    pub fn point_jacobian(
        &mut self,
        body: BodyId,
        point: [f64; 3],
        jacp: &mut [f64],
    ) -> Result<(), MujocoError> {
        self.data.jac_point(point, body, jacp, &mut self.jacr)
    }

    /// Total mass of the robot subtree rooted at `root` [kg].
    pub fn mass(&self, root: BodyId) -> f64 {
        self.model().body_subtreemass()[root.index()]
    }

    /// Centre of mass of the subtree rooted at `root`, world frame [m].
    pub fn com(&self, root: BodyId) -> Vector3<f64> {
        let c = &self.data.subtree_com()[3 * root.index()..];
        Vector3::new(c[0], c[1], c[2])
    }

    /// `q̇`-space difference `q2 ⊖ q1` (`mj_differentiatePos` with dt = 1), length nv.
    pub fn difference(&self, q2: &[f64], q1: &[f64]) -> Result<DVector<f64>, MujocoError> {
        let mut v = vec![0.0; self.model().nv()];
        self.model().differentiate_pos(&mut v, 1.0, q1, q2)?;
        Ok(DVector::from_vec(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::finite_difference::{directional_derivative, unit_velocity};
    use crate::robot::frames::twist_transform;

    const ARM: &str = r#"<mujoco><compiler angle="radian"/><worldbody>
      <body name="base" pos="0 0 1"><freejoint name="base"/><inertial pos="0 0 0" mass="5" diaginertia="0.2 0.3 0.25"/>
        <body name="l1" pos="0.2 0 0.1"><joint name="j1" axis="0.3 0.9 0.1"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.02 0.015"/>
          <site name="tip" pos="0.3 0.1 -0.05" quat="0.8 0.2 0.5 0.1"/>
        </body></body></worldbody></mujoco>"#;

    /// Twist (linear, angular) in world axes that takes pose a to pose b in unit time.
    fn world_twist(a: &Isometry3<f64>, b: &Isometry3<f64>) -> nalgebra::Vector6<f64> {
        let v = b.translation.vector - a.translation.vector;
        let w = (b.rotation * a.rotation.inverse()).scaled_axis();
        nalgebra::Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }

    #[test]
    fn frame_jacobians_match_finite_differences_in_world_and_local_axes() {
        let model = Arc::new(Model::from_xml_string(ARM).unwrap());
        let site = FrameRef::Site(model.site("tip").unwrap());
        let mut q = model.qpos0().to_vec();
        q[3..7].copy_from_slice(&[0.9, 0.1, -0.3, 0.3]);
        let n = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        q[3..7].iter_mut().for_each(|x| *x /= n);
        q[7] = 0.6;
        let mut cfg = Configuration::new(model.clone(), &q).unwrap();
        let jw = cfg.jacobian(site, Axes::World).unwrap();
        let jl = cfg.jacobian(site, Axes::Local).unwrap();
        let pose = cfg.pose(site);
        let h = 1e-6;
        for k in 0..model.nv() {
            // The pose's derivative as a twist: difference against the pose at q.
            let fd = directional_derivative(&model, &q, &unit_velocity(model.nv(), k), h, |qq| {
                let p = Configuration::new(model.clone(), qq).unwrap().pose(site);
                DVector::from_column_slice(world_twist(&pose, &p).as_slice())
            })
            .unwrap();
            for r in 0..6 {
                assert!(
                    (jw[(r, k)] - fd[r]).abs() < 1e-7,
                    "world dof {k} row {r}: {} vs {}",
                    jw[(r, k)],
                    fd[r]
                );
            }
            // Local axes: the same twist rotated into the frame.
            let rot_only =
                Isometry3::from_parts(nalgebra::Translation3::identity(), pose.rotation.inverse());
            let local = twist_transform(&rot_only) * fd;
            for r in 0..6 {
                assert!(
                    (jl[(r, k)] - local[r]).abs() < 1e-7,
                    "local dof {k} row {r}"
                );
            }
        }
    }
}
