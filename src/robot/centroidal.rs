//! The centroidal momentum matrix `A(q)` (paper eq. 6): `h = A q̇`, linear rows then angular rows.

use nalgebra::{DMatrix, DVector, Vector3, Vector6};

use crate::mujoco::{BodyId, Data, ObjectId};
use crate::robot::configuration::Configuration;

/// `A(q)` (6 × nv) of the subtree rooted at `root`, with its mass and CoM.
#[derive(Debug, Clone)]
pub struct CentroidalMap {
    /// `A`: rows 0–2 map q̇ to linear momentum [kg·m/s], rows 3–5 to angular momentum about the
    /// CoM [kg·m²/s], world axes.
    pub matrix: DMatrix<f64>,
    /// Total mass [kg].
    pub mass: f64,
    /// Centre of mass, world frame [m].
    pub com: Vector3<f64>,
}

impl CentroidalMap {
    /// `h = A q̇` (6): linear then angular momentum.
    pub fn momentum(&self, qdot: &DVector<f64>) -> DVector<f64> {
        &self.matrix * qdot
    }

    /// CoM Jacobian `J_com = A_lin / m` (3 × nv).
    pub fn com_jacobian(&self) -> DMatrix<f64> {
        self.matrix.rows(0, 3) / self.mass
    }
}

/// MuJoCo's own ground truth of the centroidal momentum of the subtree at `root` (6: linear
/// [kg·m/s], then angular about its CoM [kg·m²/s], world axes): mass · `subtree_linvel` and
/// `subtree_angmom`, valid after `mj_subtreeVel`.
pub fn subtree_momentum(data: &Data, root: BodyId) -> Vector6<f64> {
    let b = root.index();
    let mass = data.model().body_subtreemass()[b];
    let lin = &data.subtree_linvel()[3 * b..3 * b + 3];
    let ang = &data.subtree_angmom()[3 * b..3 * b + 3];
    Vector6::new(
        mass * lin[0],
        mass * lin[1],
        mass * lin[2],
        ang[0],
        ang[1],
        ang[2],
    )
}

/// `res = I v` for a MuJoCo spatial inertia `I` (10 numbers: xx yy zz xy xz yz, m·c, m) and a
/// motion vector `v` = (angular, linear); returns (angular, linear) momentum.
#[inline]
fn mul_inertia(i: &[f64], v: &[f64]) -> [f64; 6] {
    [
        i[0] * v[0] + i[3] * v[1] + i[4] * v[2] - i[8] * v[4] + i[7] * v[5],
        i[3] * v[0] + i[1] * v[1] + i[5] * v[2] + i[8] * v[3] - i[6] * v[5],
        i[4] * v[0] + i[5] * v[1] + i[2] * v[2] - i[7] * v[3] + i[6] * v[4],
        i[8] * v[1] - i[7] * v[2] + i[9] * v[3],
        i[6] * v[2] - i[8] * v[0] + i[9] * v[4],
        i[7] * v[0] - i[6] * v[1] + i[9] * v[5],
    ]
}

/// Workspace for `A(q)`, reused across control ticks.
#[derive(Debug, Clone)]
pub struct CentroidalMomentum {
    root: BodyId,
    composite: Vec<f64>,
}

impl CentroidalMomentum {
    /// For the robot whose floating base is `root` (its subtree is the robot).
    pub fn new(root: BodyId) -> Self {
        CentroidalMomentum {
            root,
            composite: Vec::new(),
        }
    }

    /// Computes `A(q)` into `out` (6 × nv) in O(nbody + nv).
    ///
    /// After `mj_comPos`, every body's inertia (`cinert`) and every dof's motion axis (`cdof`)
    /// are expressed in one frame: world axes, origin at the robot's CoM (the root's subtree
    /// CoM). A unit velocity of dof k moves the whole subtree of its body with the spatial
    /// velocity `cdof[k]`, so column k of A is the composite inertia of that subtree times
    /// `cdof[k]`. The composite inertias are accumulated leaf-to-root from `cinert` (what
    /// `mj_crb` does, without also forming the mass matrix, which A does not need).
    #[allow(non_snake_case)]
    pub fn compute_into(
        &mut self,
        cfg: &Configuration,
        out: &mut DMatrix<f64>,
    ) -> CentroidalSummary {
        let model = cfg.model();
        let data = cfg.data();
        let (nbody, nv) = (model.nbody(), model.nv());
        self.composite.clear();
        self.composite.extend_from_slice(data.cinert());
        let parents = model.body_parents();
        for b in (1..nbody).rev() {
            let p = parents[b] as usize;
            if p != 0 {
                for k in 0..10 {
                    self.composite[10 * p + k] += self.composite[10 * b + k];
                }
            }
        }
        if out.nrows() != 6 || out.ncols() != nv {
            *out = DMatrix::zeros(6, nv);
        }
        let cdof = data.cdof();
        let dof_body = model.dof_body();
        let root = self.root.index();
        for k in 0..nv {
            let b = dof_body[k] as usize;
            // Only dofs inside the robot's subtree contribute to its momentum.
            let col = if model.body_roots()[b] as usize == root {
                mul_inertia(
                    &self.composite[10 * b..10 * b + 10],
                    &cdof[6 * k..6 * k + 6],
                )
            } else {
                [0.0; 6]
            };
            out[(0, k)] = col[3];
            out[(1, k)] = col[4];
            out[(2, k)] = col[5];
            out[(3, k)] = col[0];
            out[(4, k)] = col[1];
            out[(5, k)] = col[2];
        }
        CentroidalSummary {
            mass: cfg.mass(self.root),
            com: cfg.com(self.root),
        }
    }

    /// Computes `A(q)` with its mass and CoM.
    pub fn compute(&mut self, cfg: &Configuration) -> CentroidalMap {
        let mut matrix = DMatrix::zeros(6, cfg.model().nv());
        let s = self.compute_into(cfg, &mut matrix);
        CentroidalMap {
            matrix,
            mass: s.mass,
            com: s.com,
        }
    }
}

/// Mass [kg] and CoM [m] that come with `A`.
#[derive(Debug, Clone, Copy)]
pub struct CentroidalSummary {
    /// Total mass [kg].
    pub mass: f64,
    /// CoM, world frame [m].
    pub com: Vector3<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mujoco::{Data, Model};
    use crate::robot::finite_difference::{directional_derivative, unit_velocity};
    use rand::{Rng, SeedableRng};
    use std::sync::Arc;

    /// A free-floating tree with oblique axes, off-centre inertias and a static body beside it.
    pub(crate) const TREE: &str = r#"<mujoco><compiler angle="radian"/><option gravity="0 0 0"/><worldbody>
      <body name="wall" pos="3 0 0"><geom type="box" size="0.1 0.1 0.1"/></body>
      <body name="base" pos="0 0 1"><freejoint name="base"/><inertial pos="0.01 0.02 -0.03" mass="5" fullinertia="0.2 0.3 0.25 0.01 -0.02 0.015"/>
        <body name="a1" pos="0.2 0 0.1"><joint name="j1" axis="0.3 0.9 0.1"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.02 0.015"/>
          <body name="a2" pos="0.2 0.05 0" quat="0.9 0.1 0.3 0.2"><joint name="j2" axis="1 0 0.4"/><inertial pos="0.05 0.02 0" mass="0.5" diaginertia="0.004 0.003 0.002"/></body>
        </body>
        <body name="b1" pos="-0.2 0 -0.1"><joint name="j3" axis="0 0 1"/><inertial pos="0 0 -0.2" mass="2" diaginertia="0.03 0.03 0.01"/></body>
      </body></worldbody></mujoco>"#;

    #[test]
    fn a_qdot_equals_mujocos_subtree_momentum_at_random_states() {
        let model = Arc::new(Model::from_xml_string(TREE).unwrap());
        let base = model.body("base").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut cmm = CentroidalMomentum::new(base);
        let mut data = Data::new(model.clone());
        for _ in 0..300 {
            let mut q: Vec<f64> = (0..model.nq()).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
            q[3..7].iter_mut().for_each(|x| *x /= n);
            let qdot = DVector::from_fn(model.nv(), |_, _| rng.gen_range(-2.0..2.0));
            let cfg = Configuration::new(model.clone(), &q).unwrap();
            let map = cmm.compute(&cfg);
            let h = map.momentum(&qdot);

            data.qpos_mut().copy_from_slice(&q);
            data.qvel_mut().copy_from_slice(qdot.as_slice());
            data.forward();
            data.subtree_vel();
            let truth = subtree_momentum(&data, base);
            let scale = h.norm().max(1e-12);
            for i in 0..6 {
                assert!(
                    (h[i] - truth[i]).abs() <= 1e-9 * scale,
                    "row {i}: A q̇ = {} vs MuJoCo {}",
                    h[i],
                    truth[i]
                );
            }
            assert!((map.mass - 8.5).abs() < 1e-12);
        }
    }

    #[test]
    fn com_jacobian_is_the_linear_part_over_the_mass_and_matches_finite_differences() {
        let model = Arc::new(Model::from_xml_string(TREE).unwrap());
        let base = model.body("base").unwrap();
        let mut q = model.qpos0().to_vec();
        q[7] = 0.4;
        q[8] = -0.7;
        q[9] = 0.2;
        let cfg = Configuration::new(model.clone(), &q).unwrap();
        let map = CentroidalMomentum::new(base).compute(&cfg);
        let jc = map.com_jacobian();
        let h = 1e-6;
        for k in 0..model.nv() {
            let fd = directional_derivative(&model, &q, &unit_velocity(model.nv(), k), h, |q| {
                let c = Configuration::new(model.clone(), q).unwrap().com(base);
                DVector::from_column_slice(c.as_slice())
            })
            .unwrap();
            for r in 0..3 {
                assert!(
                    (jc[(r, k)] - fd[r]).abs() < 1e-7,
                    "dof {k} row {r}: {} vs {}",
                    jc[(r, k)],
                    fd[r]
                );
            }
        }
    }
}
