//! Model: owns an `mjModel` (immutable after loading); loading, accessors and range checks are
//! its submodules.

use std::ptr::NonNull;

use super::error::MujocoError;
use super::sys;

mod accessors;
mod load;
mod validate;

pub use validate::{MAX_INERTIA, MAX_LENGTH_M, MAX_MASS_KG};

/// `mjDSBL_CONTACT` of MuJoCo 2.2's `mjtDisableBit`.
const CONTACT_DISABLE_BIT: i32 = 1 << 4;
/// `mjDSBL_FILTERPARENT` of MuJoCo 2.2's `mjtDisableBit`.
const FILTERPARENT_DISABLE_BIT: i32 = 1 << 9;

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

impl Model {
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
    use crate::mujoco::ids::JointId;
    use std::path::Path;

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
