//! Large reorientations: cyclic joint motions whose geometric phase turns the floating robot
//! with zero momentum (as a falling cat or an astronaut does), then `ATT` for what is left.

pub mod bound;
pub mod cycle;
pub mod damper;
pub mod fourier;
pub mod guide;
pub mod plan;
pub mod posture;
pub mod primitive;
pub mod record;
pub mod sequence;
pub mod stages;
pub mod table;
