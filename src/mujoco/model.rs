//! Model: owns an `mjModel` (immutable after loading) and loads it from files, strings or memory.

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int};
use std::path::Path;
use std::ptr::NonNull;
use std::sync::Mutex;

use super::error::{init, MujocoError};
use super::ids::{
    BodyId, CameraId, FromIndex, GeomId, JointId, KeyId, ObjectId, ObjectKind, SiteId,
};
use super::sys;

/// `mjDSBL_CONTACT` of MuJoCo 2.2's `mjtDisableBit`.
const CONTACT_DISABLE_BIT: i32 = 1 << 4;
/// `mjDSBL_FILTERPARENT` of MuJoCo 2.2's `mjtDisableBit`.
const FILTERPARENT_DISABLE_BIT: i32 = 1 << 9;

/// MuJoCo's parser and compiler keep global state; one load at a time.
static LOAD_LOCK: Mutex<()> = Mutex::new(());

/// The type of a joint (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// 7 qpos (position, quaternion w x y z), 6 dofs (linear world-frame, angular body-frame).
    Free,
    /// 4 qpos, 3 dofs.
    Ball,
    /// 1 qpos, 1 dof, translation.
    Slide,
    /// 1 qpos, 1 dof, rotation.
    Hinge,
}

/// The largest length of a model [m]: positions, sizes, keyframe coordinates. Beyond it, double
/// precision no longer resolves a robot's millimetres.
pub const MAX_LENGTH_M: f64 = 1e4;
/// The largest mass of a body [kg].
pub const MAX_MASS_KG: f64 = 1e6;
/// The largest inertia or armature [kg·m²].
pub const MAX_INERTIA: f64 = 1e9;

/// The message MuJoCo wrote into a zeroed error buffer of a load or a save.
fn error_text(error: &[c_char]) -> String {
    // SAFETY: the buffer was zeroed and MuJoCo writes at most its length − 1 characters, so it
    // is NUL-terminated whether MuJoCo wrote a message or not.
    unsafe { CStr::from_ptr(error.as_ptr()) }
        .to_string_lossy()
        .trim()
        .to_string()
}

/// The shape of a geom (`mjtGeom`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeomType {
    /// An infinite plane.
    Plane,
    /// A height field.
    HeightField,
    /// A sphere (size: radius).
    Sphere,
    /// A capsule along its z axis (size: radius, half-length).
    Capsule,
    /// An ellipsoid (size: the three semi-axes).
    Ellipsoid,
    /// A cylinder along its z axis (size: radius, half-length).
    Cylinder,
    /// A box (size: the three half-extents).
    Box,
    /// A mesh.
    Mesh,
}

/// An owned, immutable MuJoCo model. `Send + Sync`: after loading nothing writes to it.
pub struct Model {
    raw: NonNull<sys::mjModel>,
}

// SAFETY: an mjModel is plain memory that MuJoCo only reads after mj_loadXML returns; we hand
// out no mutable access, so sharing it across threads (each with its own mjData) is sound —
// MuJoCo's own multi-threaded samples do exactly this.
unsafe impl Send for Model {}
// SAFETY: see Send.
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: raw came from mj_loadXML and is freed exactly once, here.
        unsafe { sys::mj_deleteModel(self.raw.as_ptr()) }
    }
}

/// A heap-allocated `mjVFS` (it is ~2 MB, too large for the stack), freed on drop.
struct Vfs(Box<sys::mjVFS>);

impl Vfs {
    fn new() -> Self {
        // SAFETY: mjVFS is plain old data (ints, chars, pointers); all-zero is a valid value,
        // and mj_defaultVFS then initialises it as MuJoCo expects.
        let mut vfs: Box<sys::mjVFS> = unsafe { Box::new_zeroed().assume_init() };
        // SAFETY: vfs points to a live mjVFS.
        unsafe { sys::mj_defaultVFS(vfs.as_mut()) };
        Vfs(vfs)
    }

    fn add(&mut self, name: &str, contents: &[u8]) -> Result<(), MujocoError> {
        let cname = CString::new(name).map_err(|_| MujocoError::Load {
            file: name.to_string(),
            message: "file name contains a NUL byte".into(),
        })?;
        let size = c_int::try_from(contents.len()).map_err(|_| MujocoError::Load {
            file: name.to_string(),
            message: "file too large for MuJoCo's virtual file system".into(),
        })?;
        // SAFETY: cname is NUL-terminated; MuJoCo allocates `size` bytes for the new file.
        let rc = unsafe { sys::mj_makeEmptyFileVFS(self.0.as_mut(), cname.as_ptr(), size) };
        if rc != 0 {
            return Err(MujocoError::Load {
                file: name.to_string(),
                message: format!("cannot add to MuJoCo's virtual file system (code {rc}: 1 = full, 2 = duplicate name)"),
            });
        }
        let slot = (self.0.nfile - 1) as usize;
        // SAFETY: mj_makeEmptyFileVFS just allocated filedata[slot] with exactly `size` bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(
                contents.as_ptr(),
                self.0.filedata[slot] as *mut u8,
                contents.len(),
            )
        };
        Ok(())
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: frees the buffers mj_makeEmptyFileVFS allocated; the box itself is Rust's.
        unsafe { sys::mj_deleteVFS(self.0.as_mut()) }
    }
}

impl Model {
    /// Loads an MJCF file from disk; `<include>`s resolve relative to its directory.
    pub fn from_xml_file(path: &Path) -> Result<Model, MujocoError> {
        // Read it ourselves first so a missing or unreadable file gets the OS's reason.
        let metadata = std::fs::metadata(path).map_err(|source| MujocoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        if metadata.is_dir() {
            // Opening a directory succeeds on Linux; MuJoCo would then say "FILE_READ_ERROR".
            return Err(MujocoError::Io {
                path: path.to_path_buf(),
                source: std::io::ErrorKind::IsADirectory.into(),
            });
        }
        std::fs::File::open(path).map_err(|source| MujocoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let cpath =
            CString::new(path.to_string_lossy().as_bytes()).map_err(|_| MujocoError::Load {
                file: path.display().to_string(),
                message: "path contains a NUL byte".into(),
            })?;
        Self::load(&cpath, None, &path.display().to_string())
    }

    /// Loads a model from in-memory files (MuJoCo's VFS): `main` names the file to load among
    /// `files` (name, contents); its `<include file=...>`s resolve to the other files by name.
    pub fn from_memory(main: &str, files: &[(&str, &str)]) -> Result<Model, MujocoError> {
        let mut vfs = Vfs::new();
        for (name, contents) in files {
            vfs.add(name, contents.as_bytes())?;
        }
        let cmain = CString::new(main).map_err(|_| MujocoError::Load {
            file: main.to_string(),
            message: "file name contains a NUL byte".into(),
        })?;
        Self::load(&cmain, Some(&vfs), main)
    }

    /// URDF text as MJCF text, through MuJoCo's own URDF import (`mj_loadXML` from the VFS,
    /// then `mj_saveLastXML` of what it parsed); `shown` names the file in errors.
    pub fn urdf_to_mjcf(urdf: &str, shown: &str) -> Result<String, MujocoError> {
        init()?;
        let io = |source| MujocoError::Io {
            path: shown.into(),
            source,
        };
        let dir = tempfile::tempdir().map_err(io)?;
        let out = dir.path().join("robot.xml");
        let cout =
            CString::new(out.to_string_lossy().as_bytes()).map_err(|_| MujocoError::Load {
                file: out.display().to_string(),
                message: "path contains a NUL byte".into(),
            })?;
        let mut vfs = Vfs::new();
        vfs.add("robot.urdf", urdf.as_bytes())?;
        let name = CString::new("robot.urdf").expect("no NUL");
        let mut error = vec![0 as c_char; 1024];

        // mj_saveLastXML writes what the last mj_loadXML of the process parsed: both under the
        // load lock, so no other load comes between.
        let _guard = LOAD_LOCK.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: the name is NUL-terminated and in the live VFS; error has the length we pass.
        let raw = unsafe {
            sys::mj_loadXML(
                name.as_ptr(),
                vfs.0.as_ref() as *const sys::mjVFS,
                error.as_mut_ptr(),
                error.len() as c_int,
            )
        };
        let Some(raw) = NonNull::new(raw) else {
            return Err(MujocoError::Load {
                file: shown.into(),
                message: error_text(&error),
            });
        };
        // SAFETY: raw is the model just loaded, deleted right after; out is a path in our
        // temporary directory.
        let saved = unsafe {
            let ok = sys::mj_saveLastXML(
                cout.as_ptr(),
                raw.as_ptr(),
                error.as_mut_ptr(),
                error.len() as c_int,
            );
            sys::mj_deleteModel(raw.as_ptr());
            ok
        };
        if saved == 0 {
            return Err(MujocoError::Load {
                file: shown.into(),
                message: error_text(&error),
            });
        }
        std::fs::read_to_string(&out).map_err(io)
    }

    /// Loads a model from one MJCF string (no includes).
    pub fn from_xml_string(xml: &str) -> Result<Model, MujocoError> {
        Self::from_memory("model.xml", &[("model.xml", xml)])
    }

    fn load(filename: &CStr, vfs: Option<&Vfs>, shown: &str) -> Result<Model, MujocoError> {
        init()?;
        let mut error = vec![0 as c_char; 1024];
        let vfs_ptr = vfs.map_or(std::ptr::null(), |v| v.0.as_ref() as *const sys::mjVFS);
        let raw = {
            let _guard = LOAD_LOCK.lock().unwrap_or_else(|p| p.into_inner());
            // SAFETY: filename is NUL-terminated, vfs is null or a live VFS, error has the
            // length we pass.
            unsafe {
                sys::mj_loadXML(
                    filename.as_ptr(),
                    vfs_ptr,
                    error.as_mut_ptr(),
                    error.len() as c_int,
                )
            }
        };
        match NonNull::new(raw) {
            Some(raw) => Ok(Model { raw }),
            None => Err(MujocoError::Load {
                file: shown.to_string(),
                message: error_text(&error),
            }),
        }
    }

    /// Takes ownership of a model MuJoCo allocated (freed once, on drop).
    pub(crate) fn from_raw(raw: NonNull<sys::mjModel>) -> Model {
        Model { raw }
    }

    pub(crate) fn raw(&self) -> &sys::mjModel {
        // SAFETY: raw is a live mjModel for as long as self lives.
        unsafe { self.raw.as_ref() }
    }

    pub(crate) fn as_ptr(&self) -> *const sys::mjModel {
        self.raw.as_ptr()
    }

    fn array<T>(&self, ptr: *const T, len: usize) -> &[T] {
        if len == 0 || ptr.is_null() {
            return &[];
        }
        // SAFETY: every array of mjModel that we expose is allocated by MuJoCo with the length
        // the model states (callers pass that length), and lives as long as the model.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }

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

    /// The first number of the model that is not finite or beyond its range, as "body 'X' pos
    /// = [1e30, 0, 0] is out of range: valid |value| ≤ 10000 m". MuJoCo 2.2 reads `nan`, `inf`
    /// and absurd magnitudes in an MJCF without a word, and they would surface only as wrong
    /// numbers later (a robot 10³⁰ m away "cannot see its goal").
    pub fn first_out_of_range(&self) -> Option<String> {
        let m = self.raw();
        let (nbody, njnt, ngeom, nsite, ncam, nu, nkey) = (
            self.nbody(),
            self.njnt(),
            self.ngeom(),
            self.nsite(),
            self.ncam(),
            self.nu(),
            self.nkey(),
        );
        let (nv, nq) = (self.nv(), self.nq());
        // (kind, field, array, count, stride, largest magnitude, unit); f64::MAX: finite only.
        #[allow(clippy::type_complexity)]
        let fields: [(ObjectKind, &str, *const f64, usize, usize, f64, &str); 22] = [
            (
                ObjectKind::Body,
                "pos",
                m.body_pos,
                nbody,
                3,
                MAX_LENGTH_M,
                "m",
            ),
            (
                ObjectKind::Body,
                "quat",
                m.body_quat,
                nbody,
                4,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Body,
                "ipos",
                m.body_ipos,
                nbody,
                3,
                MAX_LENGTH_M,
                "m",
            ),
            (
                ObjectKind::Body,
                "iquat",
                m.body_iquat,
                nbody,
                4,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Body,
                "mass",
                m.body_mass,
                nbody,
                1,
                MAX_MASS_KG,
                "kg",
            ),
            (
                ObjectKind::Body,
                "inertia",
                m.body_inertia,
                nbody,
                3,
                MAX_INERTIA,
                "kg·m²",
            ),
            (
                ObjectKind::Joint,
                "pos",
                m.jnt_pos,
                njnt,
                3,
                MAX_LENGTH_M,
                "m",
            ),
            (ObjectKind::Joint, "axis", m.jnt_axis, njnt, 3, f64::MAX, ""),
            (
                ObjectKind::Joint,
                "range",
                m.jnt_range,
                njnt,
                2,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Joint,
                "stiffness",
                m.jnt_stiffness,
                njnt,
                1,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Geom,
                "pos",
                m.geom_pos,
                ngeom,
                3,
                MAX_LENGTH_M,
                "m",
            ),
            (
                ObjectKind::Geom,
                "quat",
                m.geom_quat,
                ngeom,
                4,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Geom,
                "size",
                m.geom_size,
                ngeom,
                3,
                MAX_LENGTH_M,
                "m",
            ),
            (
                ObjectKind::Site,
                "pos",
                m.site_pos,
                nsite,
                3,
                MAX_LENGTH_M,
                "m",
            ),
            (
                ObjectKind::Camera,
                "pos",
                m.cam_pos,
                ncam,
                3,
                MAX_LENGTH_M,
                "m",
            ),
            (
                ObjectKind::Camera,
                "quat",
                m.cam_quat,
                ncam,
                4,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Camera,
                "fovy",
                m.cam_fovy,
                ncam,
                1,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Actuator,
                "gainprm",
                m.actuator_gainprm,
                nu,
                10,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Actuator,
                "biasprm",
                m.actuator_biasprm,
                nu,
                10,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Actuator,
                "ctrlrange",
                m.actuator_ctrlrange,
                nu,
                2,
                f64::MAX,
                "",
            ),
            (
                ObjectKind::Key,
                "qpos",
                m.key_qpos,
                nkey,
                nq,
                MAX_LENGTH_M,
                "m or rad",
            ),
            (
                ObjectKind::Joint,
                "armature (per dof)",
                m.dof_armature,
                nv,
                1,
                MAX_INERTIA,
                "kg·m²",
            ),
        ];
        for (kind, field, ptr, count, stride, limit, unit) in fields {
            let values = self.array(ptr, count * stride);
            if let Some(k) = values.iter().position(|v| !(v.abs() <= limit)) {
                let i = k / stride;
                // Armature is per dof: name the joint that owns the dof.
                let (index, shown_kind) = if field.starts_with("armature") {
                    let j = self.array(m.dof_jntid, nv)[i].max(0) as usize;
                    (j, ObjectKind::Joint)
                } else {
                    (i, kind)
                };
                let row = &values[i * stride..(i + 1) * stride];
                let why = if !values[k].is_finite() {
                    "is not finite".to_string()
                } else {
                    format!("is out of range: valid |value| ≤ {limit:e} {unit}")
                };
                return Some(format!(
                    "{} '{}' {field} = {row:?} {why}",
                    shown_kind.word(),
                    self.name_of(shown_kind, index)
                ));
            }
        }
        let opt = &m.opt;
        if !opt.timestep.is_finite() || opt.gravity.iter().any(|v| !v.is_finite()) {
            return Some(format!(
                "option timestep = {}, gravity = {:?} is not finite",
                opt.timestep, opt.gravity
            ));
        }
        None
    }

    /// Sets the offscreen buffer (`<visual><global offwidth offheight>`) to what floatsim renders,
    /// whatever the file asks; only while the model is not shared yet (`&mut`).
    pub fn set_offscreen_size(&mut self, width: usize, height: usize) {
        // SAFETY: &mut self is the only handle to this model; vis is plain data.
        let global = unsafe { &mut self.raw.as_mut().vis.global };
        global.offwidth = width as i32;
        global.offheight = height as i32;
    }

    pub(crate) fn check_len(
        &self,
        what: &'static str,
        got: usize,
        expected: usize,
    ) -> Result<(), MujocoError> {
        if got == expected {
            Ok(())
        } else {
            Err(MujocoError::Length {
                what,
                got,
                expected,
            })
        }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PENDULUM: &str = r#"<mujoco><compiler angle="radian"/><worldbody><body name="link"><joint name="hinge" type="hinge" axis="0 1 0" range="-1 1" limited="true"/><geom type="capsule" size="0.02" fromto="0 0 0 0 0 -0.5" mass="1"/></body></worldbody></mujoco>"#;

    #[test]
    fn loads_from_a_string_and_reports_sizes() {
        let m = Model::from_xml_string(PENDULUM).expect("valid MJCF");
        assert_eq!((m.nq(), m.nv(), m.nbody()), (1, 1, 2));
        let j = m.joint("hinge").unwrap();
        assert_eq!(m.joint_range(j), Some((-1.0, 1.0)));
    }

    #[test]
    fn load_error_carries_mujocos_message_and_the_file() {
        let err = Model::from_xml_string(
            "<mujoco><worldbody><body><geom type='sphere'/></body></worldbdy></mujoco>",
        )
        .unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("MuJoCo could not load 'model.xml': "),
            "{text}"
        );
        assert!(
            text.to_lowercase().contains("line"),
            "MuJoCo's text names the line: {text}"
        );
    }

    #[test]
    fn missing_file_is_an_io_error_naming_the_path() {
        let err = Model::from_xml_file(Path::new("/nonexistent/scene.xml")).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/scene.xml"), "{err}");
    }

    #[test]
    fn unknown_names_list_the_valid_ones() {
        let m = Model::from_xml_string(PENDULUM).unwrap();
        let err = m.joint("hinje").unwrap_err().to_string();
        assert_eq!(err, "joint 'hinje' not found in the model; joints: [hinge]");
        assert!(m.checked::<JointId>(3).is_err());
    }

    #[test]
    fn integrate_checks_lengths_before_calling_mujoco() {
        let m = Model::from_xml_string(PENDULUM).unwrap();
        let mut q = vec![0.0; 2];
        assert!(m.integrate_pos(&mut q, &[1.0], 0.1).is_err());
    }
}
