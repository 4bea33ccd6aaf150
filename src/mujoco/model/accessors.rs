//! Model's accessors: sizes, names and ids, the arrays MuJoCo compiled, and the few edits made
//! before the model is shared.

use std::ffi::{CStr, CString};
use std::os::raw::c_int;

use super::{GeomType, JointType, Model, CONTACT_DISABLE_BIT, FILTERPARENT_DISABLE_BIT};
use crate::mujoco::error::MujocoError;
use crate::mujoco::ids::{
    BodyId, CameraId, FromIndex, GeomId, JointId, KeyId, ObjectId, ObjectKind, SiteId,
};
use crate::mujoco::sys;

impl Model {
    /// Number of generalized coordinates `nq`.
    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    /// Number of degrees of freedom `nv`.
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    /// Number of actuators `nu`.
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    /// Number of bodies, the world included.
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        self.raw().njnt as usize
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        self.raw().ngeom as usize
    }
    /// Number of sites.
    pub fn nsite(&self) -> usize {
        self.raw().nsite as usize
    }
    /// Number of cameras.
    pub fn ncam(&self) -> usize {
        self.raw().ncam as usize
    }
    /// Number of keyframes.
    pub fn nkey(&self) -> usize {
        self.raw().nkey as usize
    }
    /// Number of equality constraints.
    pub fn neq(&self) -> usize {
        self.raw().neq as usize
    }
    /// Simulation timestep [s].
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }
    /// Gravity [m/s²].
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }
    /// The integrator's name (`Euler`, `RK4`, `implicit`).
    pub fn integrator(&self) -> &'static str {
        match self.raw().opt.integrator {
            0 => "Euler",
            1 => "RK4",
            2 => "implicit",
            _ => "unknown",
        }
    }

    /// The name of object `index` of `kind` ("" if unnamed).
    pub fn name_of(&self, kind: ObjectKind, index: usize) -> String {
        // SAFETY: mj_id2name returns null or a NUL-terminated string inside m->names.
        let p = unsafe { sys::mj_id2name(self.as_ptr(), kind.raw() as c_int, index as c_int) };
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: see above; the string lives as long as the model.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    }

    fn count(&self, kind: ObjectKind) -> usize {
        let m = self.raw();
        (match kind {
            ObjectKind::Body => m.nbody,
            ObjectKind::Joint => m.njnt,
            ObjectKind::Geom => m.ngeom,
            ObjectKind::Site => m.nsite,
            ObjectKind::Camera => m.ncam,
            ObjectKind::Actuator => m.nu,
            ObjectKind::Key => m.nkey,
            ObjectKind::Equality => m.neq,
        }) as usize
    }

    /// All names of one kind, in id order.
    pub fn names(&self, kind: ObjectKind) -> Vec<String> {
        (0..self.count(kind))
            .map(|i| self.name_of(kind, i))
            .collect()
    }

    /// Looks up a typed id by name; a miss lists the valid names.
    pub fn id<I: ObjectId>(&self, name: &str) -> Result<I, MujocoError> {
        let unknown = || MujocoError::UnknownName {
            kind: I::KIND.word(),
            name: name.to_string(),
            valid: self
                .names(I::KIND)
                .into_iter()
                .filter(|n| !n.is_empty())
                .collect(),
        };
        let cname = CString::new(name).map_err(|_| unknown())?;
        // SAFETY: cname is NUL-terminated; mj_name2id only reads the model.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), I::KIND.raw() as c_int, cname.as_ptr()) };
        if id < 0 {
            Err(unknown())
        } else {
            Ok(I::from_index(id as usize))
        }
    }

    /// Checks an index and makes it a typed id.
    pub fn checked<I: ObjectId>(&self, index: usize) -> Result<I, MujocoError> {
        let count = self.count(I::KIND);
        if index < count {
            Ok(I::from_index(index))
        } else {
            Err(MujocoError::BadId {
                kind: I::KIND.word(),
                id: index,
                count,
            })
        }
    }

    /// The body named `name`.
    pub fn body(&self, name: &str) -> Result<BodyId, MujocoError> {
        self.id(name)
    }
    /// The joint named `name`.
    pub fn joint(&self, name: &str) -> Result<JointId, MujocoError> {
        self.id(name)
    }
    /// The site named `name`.
    pub fn site(&self, name: &str) -> Result<SiteId, MujocoError> {
        self.id(name)
    }
    /// The camera named `name`.
    pub fn camera(&self, name: &str) -> Result<CameraId, MujocoError> {
        self.id(name)
    }
    /// The keyframe named `name`.
    pub fn key(&self, name: &str) -> Result<KeyId, MujocoError> {
        self.id(name)
    }

    /// Mass of each body [kg] (length nbody).
    pub fn body_mass(&self) -> &[f64] {
        self.array(self.raw().body_mass, self.nbody())
    }
    /// Mass of each body's subtree [kg].
    pub fn body_subtreemass(&self) -> &[f64] {
        self.array(self.raw().body_subtreemass, self.nbody())
    }
    /// Parent of each body, as raw indices (length nbody).
    pub fn body_parents(&self) -> &[c_int] {
        self.array(self.raw().body_parentid, self.nbody())
    }
    /// The root body (child of the world) of each body, as raw indices (length nbody).
    pub fn body_roots(&self) -> &[c_int] {
        self.array(self.raw().body_rootid, self.nbody())
    }
    /// The root body (child of the world) above each body.
    pub fn body_root(&self, body: BodyId) -> BodyId {
        BodyId::from_index(self.array(self.raw().body_rootid, self.nbody())[body.index()] as usize)
    }
    /// The body a dof moves (length nv).
    pub fn dof_body(&self) -> &[c_int] {
        self.array(self.raw().dof_bodyid, self.nv())
    }
    /// The joint's type; a type MuJoCo 2.2 does not define is an error naming the joint.
    pub fn joint_type(&self, joint: JointId) -> Result<JointType, MujocoError> {
        match self.array(self.raw().jnt_type, self.njnt())[joint.index()] {
            0 => Ok(JointType::Free),
            1 => Ok(JointType::Ball),
            2 => Ok(JointType::Slide),
            3 => Ok(JointType::Hinge),
            other => Err(MujocoError::Value {
                what: format!(
                    "type of joint '{}'",
                    self.name_of(ObjectKind::Joint, joint.index())
                ),
                value: other.to_string(),
                valid: "0 (free), 1 (ball), 2 (slide) or 3 (hinge), MuJoCo 2.2's mjtJoint",
            }),
        }
    }
    /// The body the joint moves.
    pub fn joint_body(&self, joint: JointId) -> BodyId {
        BodyId::from_index(self.array(self.raw().jnt_bodyid, self.njnt())[joint.index()] as usize)
    }
    /// Index of the joint's first coordinate in qpos.
    pub fn joint_qposadr(&self, joint: JointId) -> usize {
        self.array(self.raw().jnt_qposadr, self.njnt())[joint.index()] as usize
    }
    /// Index of the joint's first dof in qvel.
    pub fn joint_dofadr(&self, joint: JointId) -> usize {
        self.array(self.raw().jnt_dofadr, self.njnt())[joint.index()] as usize
    }
    /// Joint axis in the body frame.
    pub fn joint_axis(&self, joint: JointId) -> [f64; 3] {
        let a = self.array(self.raw().jnt_axis, 3 * self.njnt());
        let i = 3 * joint.index();
        [a[i], a[i + 1], a[i + 2]]
    }
    /// Joint range [rad or m], `None` if the joint is not limited.
    pub fn joint_range(&self, joint: JointId) -> Option<(f64, f64)> {
        let limited = self.array(self.raw().jnt_limited, self.njnt())[joint.index()] != 0;
        let r = self.array(self.raw().jnt_range, 2 * self.njnt());
        limited.then(|| (r[2 * joint.index()], r[2 * joint.index() + 1]))
    }
    /// Joint armature (rotor inertia added to the dof) of each dof.
    pub fn dof_armature(&self) -> &[f64] {
        self.array(self.raw().dof_armature, self.nv())
    }
    /// The joint an actuator drives, if it has a joint transmission.
    pub fn actuator_joint(&self, actuator: usize) -> Option<JointId> {
        let trntype = self.array(self.raw().actuator_trntype, self.nu())[actuator];
        let trnid = self.array(self.raw().actuator_trnid, 2 * self.nu())[2 * actuator];
        (trntype == 0 && trnid >= 0).then(|| JointId::from_index(trnid as usize))
    }
    /// The actuator's control range, `None` if unlimited.
    pub fn actuator_ctrlrange(&self, actuator: usize) -> Option<(f64, f64)> {
        let limited = self.array(self.raw().actuator_ctrllimited, self.nu())[actuator] != 0;
        let r = self.array(self.raw().actuator_ctrlrange, 2 * self.nu());
        limited.then(|| (r[2 * actuator], r[2 * actuator + 1]))
    }
    /// The actuator's gear ratio for its joint, `gear[0]` (ctrl and force are scaled by it).
    pub fn actuator_gear(&self, actuator: usize) -> f64 {
        self.array(self.raw().actuator_gear, 6 * self.nu())[6 * actuator]
    }
    /// The actuator's force range [N·m], `None` if unlimited.
    pub fn actuator_forcerange(&self, actuator: usize) -> Option<(f64, f64)> {
        let limited = self.array(self.raw().actuator_forcelimited, self.nu())[actuator] != 0;
        let r = self.array(self.raw().actuator_forcerange, 2 * self.nu());
        limited.then(|| (r[2 * actuator], r[2 * actuator + 1]))
    }
    /// Whether the actuator is a plain position servo: no activation dynamics, a fixed gain and
    /// an affine bias `−kp q − kv q̇` with the gain's kp, so that its force is
    /// `gear · (kp (ctrl − gear·q) …)`; see [`Model::actuator_gear`].
    pub fn actuator_is_position_servo(&self, actuator: usize) -> bool {
        let nu = self.nu();
        let dyn_none = self.array(self.raw().actuator_dyntype, nu)[actuator] == 0;
        let gain_fixed = self.array(self.raw().actuator_gaintype, nu)[actuator] == 0;
        let bias_affine = self.array(self.raw().actuator_biastype, nu)[actuator] == 1;
        let bias = &self.array(self.raw().actuator_biasprm, 10 * nu)[10 * actuator..];
        let kp = self.actuator_gain(actuator);
        dyn_none && gain_fixed && bias_affine && bias[0] == 0.0 && bias[1] == -kp
    }
    /// The velocity gain of an affine-bias servo, `−biasprm[2]` (kv) [N·m·s/rad].
    pub fn actuator_velocity_gain(&self, actuator: usize) -> f64 {
        -self.array(self.raw().actuator_biasprm, 10 * self.nu())[10 * actuator + 2]
    }

    /// The actuator's gain parameters (`gainprm[0]` is kp for a position servo).
    pub fn actuator_gain(&self, actuator: usize) -> f64 {
        self.array(self.raw().actuator_gainprm, 10 * self.nu())[10 * actuator]
    }
    /// The body a geom belongs to.
    pub fn geom_body(&self, geom: GeomId) -> BodyId {
        BodyId::from_index(self.array(self.raw().geom_bodyid, self.ngeom())[geom.index()] as usize)
    }
    /// A geom's shape; a type MuJoCo 2.2 does not define is an error naming the geom.
    pub fn geom_type(&self, geom: GeomId) -> Result<GeomType, MujocoError> {
        use GeomType::*;
        let code = self.array(self.raw().geom_type, self.ngeom())[geom.index()];
        [
            Plane,
            HeightField,
            Sphere,
            Capsule,
            Ellipsoid,
            Cylinder,
            Box,
            Mesh,
        ]
        .get(code.max(0) as usize)
        .copied()
        .filter(|_| code >= 0)
        .ok_or_else(|| MujocoError::Value {
            what: format!(
                "type of geom '{}'",
                self.name_of(ObjectKind::Geom, geom.index())
            ),
            value: code.to_string(),
            valid: "0 to 7, MuJoCo 2.2's mjtGeom",
        })
    }
    /// A geom's size parameters (meaning by type, see [`GeomType`]) [m].
    pub fn geom_size(&self, geom: GeomId) -> [f64; 3] {
        let a = self.array(self.raw().geom_size, 3 * self.ngeom());
        let i = 3 * geom.index();
        [a[i], a[i + 1], a[i + 2]]
    }
    /// The vertices of mesh geom `geom` in the geom's own frame [m] (MuJoCo centres and aligns
    /// a mesh on its inertia frame and the geom's pose follows), or `None` for another type.
    pub fn geom_mesh_vertices(&self, geom: GeomId) -> Option<Vec<[f64; 3]>> {
        let m = self.raw();
        let mesh = self.array(m.geom_dataid, self.ngeom())[geom.index()];
        if self.geom_type(geom).ok()? != GeomType::Mesh || mesh < 0 || mesh >= m.nmesh {
            return None;
        }
        let adr = self.array(m.mesh_vertadr, m.nmesh as usize)[mesh as usize] as usize;
        let num = self.array(m.mesh_vertnum, m.nmesh as usize)[mesh as usize] as usize;
        let vert = self.array(m.mesh_vert, 3 * m.nmeshvert as usize);
        Some(
            vert.get(3 * adr..3 * (adr + num))?
                .chunks_exact(3)
                .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
                .collect(),
        )
    }

    /// Radius of a geom's bounding sphere about its frame's origin [m].
    pub fn geom_rbound(&self, geom: GeomId) -> f64 {
        self.array(self.raw().geom_rbound, self.ngeom())[geom.index()]
    }
    /// A body's position in its parent's frame, at zero joint angles [m].
    pub fn body_pos(&self, body: BodyId) -> [f64; 3] {
        let a = self.array(self.raw().body_pos, 3 * self.nbody());
        let i = 3 * body.index();
        [a[i], a[i + 1], a[i + 2]]
    }
    /// A joint's anchor in its body's frame [m].
    pub fn joint_pos(&self, joint: JointId) -> [f64; 3] {
        let a = self.array(self.raw().jnt_pos, 3 * self.njnt());
        let i = 3 * joint.index();
        [a[i], a[i + 1], a[i + 2]]
    }
    /// A geom's position in its body's frame [m].
    pub fn geom_pos(&self, geom: GeomId) -> [f64; 3] {
        let a = self.array(self.raw().geom_pos, 3 * self.ngeom());
        let i = 3 * geom.index();
        [a[i], a[i + 1], a[i + 2]]
    }
    /// The margin of each explicit pair (`<contact><pair>`) [m]: MuJoCo reports its contact
    /// nearer than that.
    pub fn pair_margins(&self) -> &[f64] {
        self.array(self.raw().pair_margin, self.raw().npair as usize)
    }
    /// The margin every contact takes when `<option><flag override="enable">` is set [m].
    pub fn override_margin(&self) -> Option<f64> {
        // mjENBL_OVERRIDE of MuJoCo 2.2's mjtEnableBit.
        let opt = &self.raw().opt;
        (opt.enableflags & 1 != 0).then_some(opt.o_margin)
    }
    /// A geom's `contype` and `conaffinity` bit masks.
    pub fn geom_contact_bits(&self, geom: GeomId) -> (i32, i32) {
        let i = geom.index();
        (
            self.array(self.raw().geom_contype, self.ngeom())[i],
            self.array(self.raw().geom_conaffinity, self.ngeom())[i],
        )
    }
    /// The body each body is welded to (itself if it moves), as raw indices (length nbody).
    pub fn body_weld(&self) -> &[c_int] {
        self.array(self.raw().body_weldid, self.nbody())
    }
    /// Whether the body pair is in the model's `<contact><exclude>` list (either order).
    pub fn is_excluded(&self, body1: BodyId, body2: BodyId) -> bool {
        let (a, b) = (body1.index() as c_int, body2.index() as c_int);
        let signatures = self.array(self.raw().exclude_signature, self.raw().nexclude as usize);
        signatures
            .iter()
            .any(|&s| s == ((a + 1) << 16) + b + 1 || s == ((b + 1) << 16) + a + 1)
    }
    /// The model's explicit geom pairs (`<contact><pair>`), which MuJoCo checks whatever the
    /// geoms' `contype`/`conaffinity` and the parent filter say.
    pub fn explicit_pairs(&self) -> Vec<(GeomId, GeomId)> {
        let n = self.raw().npair as usize;
        let (g1, g2) = (
            self.array(self.raw().pair_geom1, n),
            self.array(self.raw().pair_geom2, n),
        );
        g1.iter()
            .zip(g2)
            .map(|(&a, &b)| {
                (
                    GeomId::from_index(a as usize),
                    GeomId::from_index(b as usize),
                )
            })
            .collect()
    }
    /// Whether MuJoCo leaves out contacts between a body and its parent (`mjDSBL_FILTERPARENT` clear).
    pub fn filters_parent(&self) -> bool {
        self.raw().opt.disableflags & FILTERPARENT_DISABLE_BIT == 0
    }
    /// Whether a geom takes part in collisions (`contype` or `conaffinity` nonzero).
    pub fn geom_collides(&self, geom: GeomId) -> bool {
        let i = geom.index();
        self.array(self.raw().geom_contype, self.ngeom())[i] != 0
            || self.array(self.raw().geom_conaffinity, self.ngeom())[i] != 0
    }
    /// A geom's contact margin [m]: MuJoCo generates a contact for a pair of geoms nearer than
    /// their margins allow (at most the sum of the two).
    pub fn geom_margin(&self, geom: GeomId) -> f64 {
        self.array(self.raw().geom_margin, self.ngeom())[geom.index()]
    }
    /// A geom's contact gap [m]: contacts closer than `margin − gap` push; the others are only reported.
    pub fn geom_gap(&self, geom: GeomId) -> f64 {
        self.array(self.raw().geom_gap, self.ngeom())[geom.index()]
    }
    /// Sets a geom's contact gap [m] (≥ 0); only while the model is not shared yet (`&mut`).
    pub fn set_geom_gap(&mut self, geom: GeomId, gap: f64) -> Result<(), MujocoError> {
        let geom = self.checked::<GeomId>(geom.index())?;
        if !(gap.is_finite() && gap >= 0.0) {
            return Err(MujocoError::Value {
                what: format!(
                    "gap of geom '{}'",
                    self.name_of(ObjectKind::Geom, geom.index())
                ),
                value: gap.to_string(),
                valid: "a finite distance ≥ 0 [m]",
            });
        }
        let n = self.ngeom();
        // SAFETY: &mut self is the only handle to this model; geom_gap has ngeom entries and
        // the index was checked above.
        unsafe {
            std::slice::from_raw_parts_mut(self.raw.as_mut().geom_gap, n)[geom.index()] = gap
        };
        Ok(())
    }
    /// Scales the mass of `body` by `mass` and its principal inertia by `inertia` (a model error
    /// of the controller's model), and updates the subtree masses; only while not shared.
    pub fn scale_body(&mut self, body: BodyId, mass: f64, inertia: f64) -> Result<(), MujocoError> {
        let body = self.checked::<BodyId>(body.index())?;
        for (what, v) in [("mass", mass), ("inertia", inertia)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(MujocoError::Value {
                    what: format!(
                        "{what} scale of body '{}'",
                        self.name_of(ObjectKind::Body, body.index())
                    ),
                    value: v.to_string(),
                    valid: "a finite factor > 0",
                });
            }
        }
        let nbody = self.nbody();
        let parents = self.body_parents().to_vec();
        // SAFETY: &mut self is the only handle to this model; body_mass and body_subtreemass
        // have nbody entries, body_inertia 3·nbody; the index was checked above.
        unsafe {
            let raw = self.raw.as_mut();
            std::slice::from_raw_parts_mut(raw.body_mass, nbody)[body.index()] *= mass;
            for v in &mut std::slice::from_raw_parts_mut(raw.body_inertia, 3 * nbody)
                [3 * body.index()..3 * body.index() + 3]
            {
                *v *= inertia;
            }
            let masses = std::slice::from_raw_parts(raw.body_mass, nbody).to_vec();
            let subtree = std::slice::from_raw_parts_mut(raw.body_subtreemass, nbody);
            subtree.copy_from_slice(&masses);
            // Children come after their parents in MuJoCo's body order.
            for b in (1..nbody).rev() {
                subtree[parents[b] as usize] += subtree[b];
            }
        }
        Ok(())
    }

    /// Sets keyframe `key`'s configuration (length nq) and controls (length nu); only while
    /// the model is not shared yet (`&mut`). A keyframe so set holds any number of values,
    /// where MJCF text caps an attribute's.
    pub fn set_key(&mut self, key: KeyId, qpos: &[f64], ctrl: &[f64]) -> Result<(), MujocoError> {
        let key = self.checked::<KeyId>(key.index())?;
        let (nq, nu, nkey) = (self.nq(), self.nu(), self.nkey());
        self.check_len("keyframe qpos", qpos.len(), nq)?;
        self.check_len("keyframe ctrl", ctrl.len(), nu)?;
        // SAFETY: &mut self is the only handle to this model; key_qpos has nkey·nq entries and
        // key_ctrl nkey·nu, the index was checked and the lengths above.
        unsafe {
            let raw = self.raw.as_mut();
            if nq > 0 {
                std::slice::from_raw_parts_mut(raw.key_qpos, nkey * nq)
                    [key.index() * nq..(key.index() + 1) * nq]
                    .copy_from_slice(qpos);
            }
            if nu > 0 {
                std::slice::from_raw_parts_mut(raw.key_ctrl, nkey * nu)
                    [key.index() * nu..(key.index() + 1) * nu]
                    .copy_from_slice(ctrl);
            }
        }
        Ok(())
    }

    /// Whether collision detection runs (`mjDSBL_CONTACT` clear).
    pub fn contacts_enabled(&self) -> bool {
        self.raw().opt.disableflags & CONTACT_DISABLE_BIT == 0
    }
    /// Turns collision detection on or off; only while the model is not shared yet (`&mut`).
    pub fn set_contacts_enabled(&mut self, on: bool) {
        // SAFETY: &mut self is the only handle to this model; opt is plain data.
        let opt = unsafe { &mut self.raw.as_mut().opt };
        if on {
            opt.disableflags &= !CONTACT_DISABLE_BIT;
        } else {
            opt.disableflags |= CONTACT_DISABLE_BIT;
        }
    }
    /// The body a camera is attached to.
    pub fn camera_body(&self, camera: CameraId) -> BodyId {
        BodyId::from_index(self.array(self.raw().cam_bodyid, self.ncam())[camera.index()] as usize)
    }
    /// The camera's position in its body frame [m].
    pub fn camera_pos(&self, camera: CameraId) -> [f64; 3] {
        let a = self.array(self.raw().cam_pos, 3 * self.ncam());
        let i = 3 * camera.index();
        [a[i], a[i + 1], a[i + 2]]
    }
    /// The camera's orientation in its body frame (w, x, y, z).
    pub fn camera_quat(&self, camera: CameraId) -> [f64; 4] {
        let a = self.array(self.raw().cam_quat, 4 * self.ncam());
        let i = 4 * camera.index();
        [a[i], a[i + 1], a[i + 2], a[i + 3]]
    }
    /// The camera's vertical field of view [deg].
    pub fn camera_fovy_deg(&self, camera: CameraId) -> f64 {
        self.array(self.raw().cam_fovy, self.ncam())[camera.index()]
    }
    /// The camera's vertical field of view [deg], refused unless a pinhole camera can have it.
    pub fn pinhole_fovy_deg(&self, camera: CameraId) -> Result<f64, MujocoError> {
        let fovy = self.camera_fovy_deg(camera);
        if fovy > 0.0 && fovy < 180.0 {
            Ok(fovy)
        } else {
            Err(MujocoError::Value {
                what: format!(
                    "fovy of camera '{}'",
                    self.name_of(ObjectKind::Camera, camera.index())
                ),
                value: format!("{fovy}°"),
                valid: "0° < fovy < 180° (a pinhole camera)",
            })
        }
    }
    /// Size of the offscreen buffer (`<visual><global offwidth offheight>`) [px].
    pub fn offscreen_size(&self) -> (usize, usize) {
        let g = &self.raw().vis.global;
        (g.offwidth.max(0) as usize, g.offheight.max(0) as usize)
    }
    /// Near and far clipping planes [m] (`znear`, `zfar` times the model extent).
    pub fn clip_planes(&self) -> (f64, f64) {
        let m = self.raw();
        (
            m.vis.map.znear as f64 * m.stat.extent,
            m.vis.map.zfar as f64 * m.stat.extent,
        )
    }
    /// A keyframe's qpos (length nq).
    pub fn key_qpos(&self, key: KeyId) -> &[f64] {
        let all = self.array(self.raw().key_qpos, self.nq() * self.nkey());
        &all[key.index() * self.nq()..(key.index() + 1) * self.nq()]
    }
    /// The default configuration `qpos0` (length nq).
    pub fn qpos0(&self) -> &[f64] {
        self.array(self.raw().qpos0, self.nq())
    }

    /// `qpos ← qpos ⊕ qvel·dt` on the configuration manifold (`mj_integratePos`): quaternions stay unit.
    pub fn integrate_pos(
        &self,
        qpos: &mut [f64],
        qvel: &[f64],
        dt: f64,
    ) -> Result<(), MujocoError> {
        self.check_len("qpos", qpos.len(), self.nq())?;
        self.check_len("qvel", qvel.len(), self.nv())?;
        // SAFETY: lengths checked against the model above.
        unsafe { sys::mj_integratePos(self.as_ptr(), qpos.as_mut_ptr(), qvel.as_ptr(), dt) };
        Ok(())
    }

    /// `qvel = (qpos2 ⊖ qpos1) / dt` (`mj_differentiatePos`), the velocity that takes qpos1 to qpos2 in dt.
    pub fn differentiate_pos(
        &self,
        qvel: &mut [f64],
        dt: f64,
        qpos1: &[f64],
        qpos2: &[f64],
    ) -> Result<(), MujocoError> {
        self.check_len("qvel", qvel.len(), self.nv())?;
        self.check_len("qpos1", qpos1.len(), self.nq())?;
        self.check_len("qpos2", qpos2.len(), self.nq())?;
        // SAFETY: lengths checked against the model above.
        unsafe {
            sys::mj_differentiatePos(
                self.as_ptr(),
                qvel.as_mut_ptr(),
                dt,
                qpos1.as_ptr(),
                qpos2.as_ptr(),
            )
        };
        Ok(())
    }
}
