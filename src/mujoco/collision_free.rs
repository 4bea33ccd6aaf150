//! CollisionFreeTwin: a copy of a model with collision detection off, to step its states.
//!
//! `mj_step` reads `mjDSBL_CONTACT` from the model, and a shared model must not change; so a
//! step that may leave out the collision pass runs on a twin, a copy (`mj_copyModel`) that
//! differs only in that flag. An mjData depends on its model's sizes only, which the twin has
//! by construction; with no contact to find, `mj_collision` sets `ncon = 0` either way and the
//! rest of the step reads the same numbers, so the step is the same bit for bit.

use std::sync::Arc;

use super::data::Data;
use super::model::Model;
use super::sys;

/// A model's copy with collision detection off, tied to the model it was made from.
pub struct CollisionFreeTwin {
    twin: Model,
    /// The original's address: a Data steps on the twin only if it is a state of that model.
    of: *const sys::mjModel,
}

// SAFETY: the twin is an owned mjModel that nothing writes to after `of` returns (as Model),
// and `of` is only compared, never dereferenced.
unsafe impl Send for CollisionFreeTwin {}
// SAFETY: see Send.
unsafe impl Sync for CollisionFreeTwin {}

impl CollisionFreeTwin {
    /// The twin of `model`.
    pub fn of(model: &Arc<Model>) -> Self {
        // SAFETY: the source is a live model; a null destination makes MuJoCo allocate the
        // copy, which the new Model owns (and frees once). Null means out of memory.
        let raw = unsafe { sys::mj_copyModel(std::ptr::null_mut(), model.as_ptr()) };
        let mut twin =
            Model::from_raw(std::ptr::NonNull::new(raw).expect("mj_copyModel ran out of memory"));
        twin.set_contacts_enabled(false);
        CollisionFreeTwin {
            twin,
            of: model.as_ptr(),
        }
    }

    /// The twin, to step `data` on: panics unless `data` is a state of the twin's original
    /// (the Arc in `data` keeps that model alive, so its address names it, and every size the
    /// mjData was allocated for is the twin's too).
    pub(crate) fn model_of(&self, data: &Data) -> *const sys::mjModel {
        assert!(
            std::ptr::eq(data.model().as_ptr(), self.of),
            "a step on a twin needs the twin of this state's model"
        );
        self.twin.as_ptr()
    }
}

impl Data {
    /// One physics step (`mj_step`) without MuJoCo's collision pass: the same as [`Data::step`]
    /// bit for bit when no pair of geoms is within its margin at any RK4 stage.
    pub fn step_without_collisions(&mut self, twin: &CollisionFreeTwin) {
        let m = twin.model_of(self);
        // SAFETY: m is the twin of this state's model (checked in model_of).
        unsafe { sys::mj_step(m, self.as_mut_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two spheres drifting apart, then one drifting into the other.
    const SPHERES: &str = r#"<mujoco>
      <option gravity="0 0 0" integrator="RK4" timestep="0.001"/>
      <worldbody>
        <body name="a"><freejoint/><geom type="sphere" size="0.05"/></body>
        <body name="b" pos="0.2 0 0"><freejoint/><geom type="sphere" size="0.05"/></body>
      </worldbody>
    </mujoco>"#;

    #[test]
    fn a_step_without_contacts_to_find_is_the_same_bit_for_bit() {
        let model = Arc::new(Model::from_xml_string(SPHERES).expect("valid MJCF"));
        let twin = CollisionFreeTwin::of(&model);
        let mut a = Data::new(model.clone());
        a.qvel_mut()[0] = -0.3;
        a.qvel_mut()[4] = 0.7;
        let mut b = a.clone();
        for _ in 0..100 {
            a.step();
            b.step_without_collisions(&twin);
        }
        assert_eq!(a.qpos(), b.qpos());
        assert_eq!(a.qvel(), b.qvel());
        assert_eq!(a.qacc_warmstart(), b.qacc_warmstart());
    }

    #[test]
    fn a_step_without_collisions_misses_a_contact_that_the_full_step_finds() {
        let model = Arc::new(Model::from_xml_string(SPHERES).expect("valid MJCF"));
        let twin = CollisionFreeTwin::of(&model);
        let mut a = Data::new(model.clone());
        a.qvel_mut()[0] = 1.0;
        let mut b = a.clone();
        for _ in 0..200 {
            a.step();
            b.step_without_collisions(&twin);
        }
        // The full step pushed the second sphere; the twin let the first pass through it.
        assert!(a.qvel()[6] > 0.1, "{}", a.qvel()[6]);
        assert_eq!(b.qvel()[6], 0.0);
    }

    #[test]
    #[should_panic(expected = "twin of this state's model")]
    fn a_twin_of_another_model_is_refused() {
        let one = Arc::new(Model::from_xml_string(SPHERES).expect("valid MJCF"));
        let other = Arc::new(Model::from_xml_string(SPHERES).expect("valid MJCF"));
        let twin = CollisionFreeTwin::of(&other);
        Data::new(one).step_without_collisions(&twin);
    }
}
