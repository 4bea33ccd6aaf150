//! Typed ids for the objects of a model (BodyId, JointId, ...) and the object kinds they name.

use super::sys;

/// The kinds of named model objects we look up, with MuJoCo's `mjtObj`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    /// `mjOBJ_BODY`
    Body,
    /// `mjOBJ_JOINT`
    Joint,
    /// `mjOBJ_GEOM`
    Geom,
    /// `mjOBJ_SITE`
    Site,
    /// `mjOBJ_CAMERA`
    Camera,
    /// `mjOBJ_ACTUATOR`
    Actuator,
    /// `mjOBJ_KEY`
    Key,
    /// `mjOBJ_EQUALITY`
    Equality,
}

impl ObjectKind {
    /// The word users read in messages.
    pub fn word(self) -> &'static str {
        match self {
            ObjectKind::Body => "body",
            ObjectKind::Joint => "joint",
            ObjectKind::Geom => "geom",
            ObjectKind::Site => "site",
            ObjectKind::Camera => "camera",
            ObjectKind::Actuator => "actuator",
            ObjectKind::Key => "keyframe",
            ObjectKind::Equality => "equality",
        }
    }

    pub(crate) fn raw(self) -> sys::mjtObj {
        match self {
            ObjectKind::Body => sys::mjtObj::mjOBJ_BODY,
            ObjectKind::Joint => sys::mjtObj::mjOBJ_JOINT,
            ObjectKind::Geom => sys::mjtObj::mjOBJ_GEOM,
            ObjectKind::Site => sys::mjtObj::mjOBJ_SITE,
            ObjectKind::Camera => sys::mjtObj::mjOBJ_CAMERA,
            ObjectKind::Actuator => sys::mjtObj::mjOBJ_ACTUATOR,
            ObjectKind::Key => sys::mjtObj::mjOBJ_KEY,
            ObjectKind::Equality => sys::mjtObj::mjOBJ_EQUALITY,
        }
    }
}

/// The construction of ids, sealed inside the MuJoCo layer: code outside `src/mujoco/` cannot
/// name this trait, so it cannot make an id from a raw index.
pub(crate) mod private {
    /// Wraps an index; only the layer that checked it calls this.
    pub trait FromIndex {
        /// Wraps an index (checked by the caller).
        fn from_index(i: usize) -> Self;
    }
}

pub(crate) use private::FromIndex;

/// A typed index into one kind of model object; only `Model` hands them out, checked (by name
/// lookup, [`Model::checked`](super::Model::checked), or as the model's own cross references).
pub trait ObjectId: Copy + private::FromIndex {
    /// The kind of object.
    const KIND: ObjectKind;
    /// The raw index.
    fn index(self) -> usize;
}

macro_rules! object_id {
    ($name:ident, $kind:expr, $doc:literal) => {
        #[doc = $doc]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(usize);

        impl private::FromIndex for $name {
            fn from_index(i: usize) -> Self {
                $name(i)
            }
        }

        impl ObjectId for $name {
            const KIND: ObjectKind = $kind;
            fn index(self) -> usize {
                self.0
            }
        }
    };
}

object_id!(
    BodyId,
    ObjectKind::Body,
    "A body of the model (0 is the world)."
);
object_id!(JointId, ObjectKind::Joint, "A joint of the model.");
object_id!(GeomId, ObjectKind::Geom, "A geom of the model.");
object_id!(SiteId, ObjectKind::Site, "A site of the model.");
object_id!(CameraId, ObjectKind::Camera, "A camera of the model.");
object_id!(
    ActuatorId,
    ObjectKind::Actuator,
    "An actuator of the model."
);
object_id!(KeyId, ObjectKind::Key, "A keyframe of the model.");
object_id!(
    EqualityId,
    ObjectKind::Equality,
    "An equality constraint of the model."
);
