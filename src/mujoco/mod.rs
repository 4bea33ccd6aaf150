//! The safe MuJoCo 2.2 + OSMesa layer: the only `unsafe` code of the crate.
//!
//! MuJoCo's velocity convention, used everywhere in floatsim: for the free joint, qvel holds the
//! linear velocity of the body origin in the **world** frame, then the angular velocity in the
//! **body** frame; `mj_jac*` and `mj_integratePos` follow it.

pub mod collision_free;
pub mod data;
pub mod error;
pub mod ids;
pub mod model;
pub mod render;
pub mod step_halves;
mod sys;

pub use collision_free::CollisionFreeTwin;
pub use data::{Contact, Data};
pub use error::{take_warnings, version, MujocoError};
pub use ids::{
    ActuatorId, BodyId, CameraId, EqualityId, GeomId, JointId, KeyId, ObjectId, ObjectKind, SiteId,
};
pub use model::{GeomType, JointType, Model};
pub use render::{gl_contexts_made, Frame, OffscreenRenderer, RenderQuality, View, MAX_PIXELS};
