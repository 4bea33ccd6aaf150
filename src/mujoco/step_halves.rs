//! `mj_step` in three parts, so that what its forward pass computes at a state serves the
//! ground truth and the camera at that state, before the controller sets `ctrl`.
//!
//! MuJoCo 2.2.2's `mj_step` is `mj_checkPos`, `mj_checkVel`, `mj_forward`, `mj_checkAcc`,
//! `mj_compareFwdInv` (when `mjENBL_FWDINV` is on), then the integrator (`mj_RungeKutta(m, d, 4)`
//! for RK4). `mj_forward` is `mj_forwardSkip(m, d, mjSTAGE_NONE, 0)`: `mj_fwdPosition`,
//! `mj_sensorPos`, `mj_energyPos` (with `mjENBL_ENERGY`), `mj_fwdVelocity`, `mj_sensorVel`,
//! `mj_energyVel` (with `mjENBL_ENERGY`), then the callback `mjcb_control`, `mj_fwdActuation`,
//! `mj_fwdAcceleration`, `mj_fwdConstraint` and `mj_sensorAcc`. `mj_fwdPosition` is
//! `mj_kinematics`, `mj_comPos`, `mj_camlight`, `mj_tendon`, `mj_crb`, `mj_factorM`,
//! `mj_collision`, `mj_makeConstraint`, `mj_transmission`, `mj_projectConstraint` (read off the
//! Debian library's machine code; between the calls it only adds to `d->timer`). Nothing before
//! `mjcb_control` reads `ctrl`, so the three parts below, called in order at one state, make the
//! same calls in the same order as `mj_step`: the same state bit for bit
//! (`tests/split_step_is_mj_step_bit_for_bit.rs`). The integrators other than Euler and RK4
//! (implicit: not in 2.2's header) run a whole `mj_step` in the last part.
//!
//! `mj_kinematics` normalizes qpos's quaternions in place (`mj_normalizeQuat`), and a
//! quaternion normalized again can change in its last bits: a state that was placed once before
//! (the ground truth's measurement) and is then stepped whole is normalized twice. The parts
//! give that step only where [`Data::normalizes_once`] holds.

use super::collision_free::CollisionFreeTwin;
use super::data::Data;
use super::sys;

const ENERGY: i32 = sys::mjtEnableBit_::mjENBL_ENERGY as i32;
const FWDINV: i32 = sys::mjtEnableBit_::mjENBL_FWDINV as i32;

impl Data {
    /// Whether the quaternions of qpos (free and ball joints) stay as they are when normalized
    /// a second time: `mj_kinematics` normalizes them in qpos (`mj_normalizeQuat`), and a
    /// normalized quaternion, normalized again, can change in its last bits. `scratch` is
    /// working memory.
    pub fn normalizes_once(&self, scratch: &mut Vec<f64>) -> bool {
        let nq = self.qpos().len();
        scratch.clear();
        scratch.extend_from_slice(self.qpos());
        scratch.extend_from_slice(self.qpos());
        let m = self.model().as_ptr();
        let (once, twice) = scratch.split_at_mut(nq);
        // SAFETY: both halves hold nq numbers, the qpos layout mj_normalizeQuat reads.
        unsafe {
            sys::mj_normalizeQuat(m, once.as_mut_ptr());
            twice.copy_from_slice(once);
            sys::mj_normalizeQuat(m, twice.as_mut_ptr());
        }
        once.iter()
            .zip(twice.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// The model a step runs on: the state's own, or its collision-free twin.
    fn stepping_model(&self, twin: Option<&CollisionFreeTwin>) -> *const sys::mjModel {
        match twin {
            Some(twin) => twin.model_of(self),
            None => self.model().as_ptr(),
        }
    }

    /// The start of `mj_step`: the state checked (`mj_checkPos`, `mj_checkVel`: a bad value
    /// resets the state, with a warning) and the bodies placed (`mj_kinematics`), so that the
    /// model a step runs on can be chosen from where the links are.
    pub fn begin_step(&mut self) {
        let m = self.model().as_ptr();
        let d = self.as_mut_ptr();
        // SAFETY: the model and the data belong together (Data holds its Model).
        unsafe {
            sys::mj_checkPos(m, d);
            sys::mj_checkVel(m, d);
            sys::mj_kinematics(m, d);
        }
    }

    /// The rest of `mj_step`'s position and velocity stages (needs [`Data::begin_step`] at
    /// this state): every position- and velocity-dependent quantity of the forward pass at
    /// this state, on the model or on its collision-free `twin`, whatever `ctrl` holds.
    pub fn forward_to_velocity(&mut self, twin: Option<&CollisionFreeTwin>) {
        let m = self.stepping_model(twin);
        let d = self.as_mut_ptr();
        // SAFETY: m is this state's model or its twin (checked in stepping_model), whose sizes
        // are the ones the mjData was allocated for. mj_kinematics reads no flag the twin
        // changes, so begin_step's ran on either.
        unsafe {
            let enabled = (*m).opt.enableflags;
            sys::mj_comPos(m, d);
            sys::mj_camlight(m, d);
            sys::mj_tendon(m, d);
            sys::mj_crb(m, d);
            sys::mj_factorM(m, d);
            sys::mj_collision(m, d);
            sys::mj_makeConstraint(m, d);
            sys::mj_transmission(m, d);
            sys::mj_projectConstraint(m, d);
            sys::mj_sensorPos(m, d);
            if enabled & ENERGY != 0 {
                sys::mj_energyPos(m, d);
            }
            sys::mj_fwdVelocity(m, d);
            sys::mj_sensorVel(m, d);
            if enabled & ENERGY != 0 {
                sys::mj_energyVel(m, d);
            }
        }
    }

    /// The end of `mj_step` (needs [`Data::forward_to_velocity`] at this state, on the same
    /// model): the forward pass from the acceleration stage on under the current `ctrl`, the
    /// acceleration check and the integration to the next state.
    pub fn finish_step(&mut self, twin: Option<&CollisionFreeTwin>) {
        let m = self.stepping_model(twin);
        let d = self.as_mut_ptr();
        // SAFETY: as in forward_to_velocity.
        unsafe {
            let integrator = (*m).opt.integrator;
            if integrator == sys::mjtIntegrator_::mjINT_RK4 as i32
                || integrator == sys::mjtIntegrator_::mjINT_EULER as i32
            {
                sys::mj_forwardSkip(m, d, sys::mjtStage_::mjSTAGE_VEL as i32, 0);
                sys::mj_checkAcc(m, d);
                if (*m).opt.enableflags & FWDINV != 0 {
                    sys::mj_compareFwdInv(m, d);
                }
                if integrator == sys::mjtIntegrator_::mjINT_RK4 as i32 {
                    sys::mj_RungeKutta(m, d, 4);
                } else {
                    sys::mj_Euler(m, d);
                }
            } else {
                // mj_step checks the state again and recomputes the forward pass from it.
                sys::mj_step(m, d);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::mujoco::Model;

    /// A tumbling free body.
    const TUMBLER: &str = r#"<mujoco>
      <option gravity="0 0 0" integrator="RK4" timestep="0.001"/>
      <worldbody>
        <body><freejoint/><geom type="box" size="0.1 0.2 0.3"/></body>
      </worldbody>
    </mujoco>"#;

    #[test]
    fn normalizes_once_tells_whether_kinematics_would_change_qpos_again() {
        let model = Arc::new(Model::from_xml_string(TUMBLER).expect("valid MJCF"));
        let mut d = Data::new(model);
        d.qvel_mut()[3..6].copy_from_slice(&[3.0, -2.0, 5.0]);
        let (mut scratch, mut settled, mut moved) = (Vec::new(), 0, 0);
        for _ in 0..2000 {
            d.step();
            let once = d.normalizes_once(&mut scratch);
            d.kinematics();
            let first = d.qpos().to_vec();
            d.kinematics();
            assert_eq!(once, first == d.qpos(), "at t = {}", d.time());
            if once {
                settled += 1;
            } else {
                moved += 1;
            }
        }
        // Both cases occur, so the check is tested both ways.
        assert!(
            settled > 100 && moved > 10,
            "{settled} settled, {moved} moved"
        );
    }
}
