//! Data: owns an `mjData` and keeps its Model alive; state arrays as slices and the pipeline calls.

use std::ptr::NonNull;
use std::sync::Arc;

use super::error::MujocoError;
use super::ids::{BodyId, KeyId, ObjectId, SiteId};
use super::model::Model;
use super::sys;

/// One contact MuJoCo found: the two geoms and their signed distance [m] (negative = penetration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// First geom.
    pub geom1: usize,
    /// Second geom.
    pub geom2: usize,
    /// Signed distance [m].
    pub dist: f64,
}

/// A MuJoCo state (`mjData`) of one model; it cannot outlive the model (it holds an `Arc`).
pub struct Data {
    raw: NonNull<sys::mjData>,
    model: Arc<Model>,
}

// SAFETY: an mjData is plain memory used by one thread at a time (Data is not Sync); moving it
// to another thread together with its Arc<Model> is what MuJoCo's threaded samples do.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: raw came from mj_makeData and is freed exactly once; the model outlives it
        // because self.model is dropped after this body runs.
        unsafe { sys::mj_deleteData(self.raw.as_ptr()) }
    }
}

impl Clone for Data {
    /// A full copy of the state (`mj_copyData` semantics through a fresh mjData).
    fn clone(&self) -> Self {
        let mut copy = Data::new(self.model.clone());
        copy.copy_from(self);
        copy
    }
}

macro_rules! state_slice {
    ($(#[$doc:meta])* $name:ident, $name_mut:ident, $field:ident, $len:expr) => {
        $(#[$doc])*
        pub fn $name(&self) -> &[f64] {
            let len = $len(self.model());
            // SAFETY: MuJoCo allocates this array with exactly `len` entries for this model.
            unsafe { std::slice::from_raw_parts(self.raw().$field, len) }
        }
        $(#[$doc])*
        pub fn $name_mut(&mut self) -> &mut [f64] {
            let len = $len(self.model());
            // SAFETY: as above; &mut self guarantees exclusive access.
            unsafe { std::slice::from_raw_parts_mut(self.raw_mut().$field, len) }
        }
    };
}

macro_rules! derived_slice {
    ($(#[$doc:meta])* $name:ident, $field:ident, $len:expr) => {
        $(#[$doc])*
        pub fn $name(&self) -> &[f64] {
            let len = $len(self.model());
            // SAFETY: MuJoCo allocates this array with exactly `len` entries for this model.
            unsafe { std::slice::from_raw_parts(self.raw().$field, len) }
        }
    };
}

/// A method running one stage of MuJoCo's pipeline on this state.
macro_rules! pipeline_stage {
    ($(#[$doc:meta])* $name:ident, $call:ident) => {
        $(#[$doc])*
        pub fn $name(&mut self) {
            // SAFETY: the model and the data belong together (Data holds its Model).
            unsafe { sys::$call(self.m(), self.raw.as_ptr()) }
        }
    };
}

impl Data {
    /// A fresh state at the model's default configuration `qpos0`.
    pub fn new(model: Arc<Model>) -> Data {
        // SAFETY: the model is live; mj_makeData allocates a matching mjData. A null return
        // means out of memory, which we treat like Rust's own allocation failure.
        let raw = unsafe { sys::mj_makeData(model.as_ptr()) };
        let raw = NonNull::new(raw).expect("mj_makeData ran out of memory");
        Data { raw, model }
    }

    /// The model this state belongs to.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// A shared handle to the model.
    pub fn model_arc(&self) -> &Arc<Model> {
        &self.model
    }

    fn raw(&self) -> &sys::mjData {
        // SAFETY: raw is live for as long as self.
        unsafe { self.raw.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut sys::mjData {
        // SAFETY: raw is live and &mut self is exclusive.
        unsafe { self.raw.as_mut() }
    }

    fn m(&self) -> *const sys::mjModel {
        self.model.as_ptr()
    }

    /// Copies another state of the same model into this one.
    pub fn copy_from(&mut self, other: &Data) {
        assert!(
            Arc::ptr_eq(&self.model, &other.model),
            "copy_from needs two Data of one Model"
        );
        // SAFETY: both mjData were made for the same model, so every array has equal size.
        unsafe { sys::mj_copyData(self.raw.as_ptr(), self.m(), other.raw.as_ptr()) };
    }

    /// Resets to `qpos0`, zero velocity, time 0 (`mj_resetData`).
    pub fn reset(&mut self) {
        // SAFETY: model and data match.
        unsafe { sys::mj_resetData(self.m(), self.raw.as_ptr()) }
    }

    /// Resets to a keyframe (`mj_resetDataKeyframe`).
    pub fn reset_to_key(&mut self, key: KeyId) -> Result<(), MujocoError> {
        let key = self.model.checked::<KeyId>(key.index())?;
        // SAFETY: key index checked above.
        unsafe { sys::mj_resetDataKeyframe(self.m(), self.raw.as_ptr(), key.index() as i32) };
        Ok(())
    }

    /// Simulation time [s].
    pub fn time(&self) -> f64 {
        self.raw().time
    }

    /// Sets the simulation time [s] (to restart from a logged state).
    pub fn set_time(&mut self, t: f64) {
        self.raw_mut().time = t;
    }

    state_slice!(
        /// Generalized coordinates (length nq): free joint position, quaternion (w x y z), hinges.
        qpos, qpos_mut, qpos, |m: &Model| m.nq()
    );
    state_slice!(
        /// Generalized velocities (length nv): free joint linear (world frame) and angular (body frame) velocity, hinges.
        qvel, qvel_mut, qvel, |m: &Model| m.nv()
    );
    state_slice!(
        /// Actuator controls (length nu); for position servos, the joint references [rad].
        ctrl, ctrl_mut, ctrl, |m: &Model| m.nu()
    );
    state_slice!(
        /// The constraint solver's warm start (length nv): part of the state a step depends on
        /// when contacts act, so a logged run restarts bit for bit only with it.
        qacc_warmstart, qacc_warmstart_mut, qacc_warmstart, |m: &Model| m.nv()
    );
    derived_slice!(
        /// Generalized accelerations of the last forward pass (length nv); after an RK4
        /// `mj_step`, those of its last stage.
        qacc, qacc, |m: &Model| m.nv()
    );
    derived_slice!(
        /// Body positions in the world, nbody × 3 [m].
        xpos, xpos, |m: &Model| 3 * m.nbody()
    );
    derived_slice!(
        /// Body rotation matrices, nbody × 9, row-major.
        xmat, xmat, |m: &Model| 9 * m.nbody()
    );
    derived_slice!(
        /// Geom positions in the world, ngeom × 3 [m].
        geom_xpos, geom_xpos, |m: &Model| 3 * m.ngeom()
    );
    derived_slice!(
        /// Geom rotation matrices, ngeom × 9, row-major.
        geom_xmat, geom_xmat, |m: &Model| 9 * m.ngeom()
    );
    derived_slice!(
        /// Site positions in the world, nsite × 3 [m].
        site_xpos, site_xpos, |m: &Model| 3 * m.nsite()
    );
    derived_slice!(
        /// Site rotation matrices, nsite × 9, row-major.
        site_xmat, site_xmat, |m: &Model| 9 * m.nsite()
    );
    derived_slice!(
        /// Camera positions in the world, ncam × 3 [m].
        cam_xpos, cam_xpos, |m: &Model| 3 * m.ncam()
    );
    derived_slice!(
        /// Camera rotation matrices, ncam × 9, row-major (columns: camera x right, y up, z backwards).
        cam_xmat, cam_xmat, |m: &Model| 9 * m.ncam()
    );
    derived_slice!(
        /// Centre of mass of each body's subtree, nbody × 3 [m] (after `mj_comPos`).
        subtree_com, subtree_com, |m: &Model| 3 * m.nbody()
    );
    derived_slice!(
        /// Linear velocity of each subtree's CoM, nbody × 3 [m/s] (after `mj_subtreeVel`).
        subtree_linvel, subtree_linvel, |m: &Model| 3 * m.nbody()
    );
    derived_slice!(
        /// Angular momentum of each subtree about its CoM, nbody × 3 [kg·m²/s] (after `mj_subtreeVel`).
        subtree_angmom, subtree_angmom, |m: &Model| 3 * m.nbody()
    );
    derived_slice!(
        /// Dof motion axes in the CoM-based frame, nv × 6 (angular, linear) (after `mj_comPos`).
        cdof, cdof, |m: &Model| 6 * m.nv()
    );
    derived_slice!(
        /// Body inertias in the CoM-based frame, nbody × 10 (after `mj_comPos`).
        cinert, cinert, |m: &Model| 10 * m.nbody()
    );

    /// The contacts of the last collision pass.
    pub fn contacts(&self) -> Vec<Contact> {
        let mut out = Vec::new();
        self.contacts_into(&mut out);
        out
    }

    /// The contacts of the last collision pass, into `out` (cleared first).
    pub fn contacts_into(&self, out: &mut Vec<Contact>) {
        out.clear();
        let d = self.raw();
        let n = d.ncon.max(0) as usize;
        if n == 0 {
            return;
        }
        // SAFETY: d.contact holds ncon valid entries after mj_collision / mj_forward.
        let raw = unsafe { std::slice::from_raw_parts(d.contact, n) };
        out.extend(raw.iter().map(|c| Contact {
            geom1: c.geom1 as usize,
            geom2: c.geom2 as usize,
            dist: c.dist,
        }));
    }

    pipeline_stage!(
        /// One physics step (`mj_step`).
        step, mj_step
    );
    pipeline_stage!(
        /// The whole forward pass without integration (`mj_forward`).
        forward, mj_forward
    );
    pipeline_stage!(
        /// Forward kinematics: body and site poses (`mj_kinematics`; cameras need `camlight`).
        kinematics, mj_kinematics
    );
    pipeline_stage!(
        /// CoM-based quantities: subtree_com, cinert, cdof (`mj_comPos`; needs kinematics).
        com_pos, mj_comPos
    );
    pipeline_stage!(
        /// Body spatial velocities `cvel` (`mj_comVel`; needs com_pos).
        com_vel, mj_comVel
    );
    pipeline_stage!(
        /// Subtree linear velocity and angular momentum (`mj_subtreeVel`; needs com_vel).
        subtree_vel, mj_subtreeVel
    );
    pipeline_stage!(
        /// Camera and light poses (`mj_camlight`; needs kinematics and com_pos).
        camlight, mj_camlight
    );
    pipeline_stage!(
        /// Collision detection only (`mj_collision`; needs kinematics).
        collision, mj_collision
    );

    /// Jacobians of a world point attached to `body`: (jacp, jacr), each 3 × nv row-major (`mj_jac`).
    pub fn jac_point(
        &self,
        point: [f64; 3],
        body: BodyId,
        jacp: &mut [f64],
        jacr: &mut [f64],
    ) -> Result<(), MujocoError> {
        let body = self.model.checked::<BodyId>(body.index())?;
        self.check_jacobian_buffers(jacp, jacr)?;
        // SAFETY: id and lengths checked; mj_jac only reads d and writes the two buffers.
        unsafe {
            sys::mj_jac(
                self.m(),
                self.raw.as_ptr(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                point.as_ptr(),
                body.index() as i32,
            )
        };
        Ok(())
    }

    /// Jacobians of a site's origin: (jacp, jacr), each 3 × nv row-major (`mj_jacSite`).
    pub fn jac_site(
        &self,
        site: SiteId,
        jacp: &mut [f64],
        jacr: &mut [f64],
    ) -> Result<(), MujocoError> {
        let site = self.model.checked::<SiteId>(site.index())?;
        self.check_jacobian_buffers(jacp, jacr)?;
        // SAFETY: id and lengths checked.
        unsafe {
            sys::mj_jacSite(
                self.m(),
                self.raw.as_ptr(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                site.index() as i32,
            )
        };
        Ok(())
    }

    /// Jacobians of a body frame's origin: (jacp, jacr), each 3 × nv row-major (`mj_jacBody`).
    pub fn jac_body(
        &self,
        body: BodyId,
        jacp: &mut [f64],
        jacr: &mut [f64],
    ) -> Result<(), MujocoError> {
        let body = self.model.checked::<BodyId>(body.index())?;
        self.check_jacobian_buffers(jacp, jacr)?;
        // SAFETY: id and lengths checked.
        unsafe {
            sys::mj_jacBody(
                self.m(),
                self.raw.as_ptr(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                body.index() as i32,
            )
        };
        Ok(())
    }

    /// Both Jacobian buffers must hold 3 × nv numbers before MuJoCo writes into them.
    fn check_jacobian_buffers(&self, jacp: &[f64], jacr: &[f64]) -> Result<(), MujocoError> {
        let nv = self.model.nv();
        self.model.check_len("jacp", jacp.len(), 3 * nv)?;
        self.model.check_len("jacr", jacr.len(), 3 * nv)
    }

    pub(crate) fn as_mut_ptr(&mut self) -> *mut sys::mjData {
        self.raw.as_ptr()
    }
}

impl std::fmt::Debug for Data {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data").field("time", &self.time()).finish()
    }
}
