//! What a reorientation's guide did, as `reorient.json` gives it: its loops, each cycle with its
//! prediction and the error measured after it, and when the turn settled.

use serde::Serialize;

/// One finished cycle.
#[derive(Debug, Clone, Serialize)]
pub struct Cycle {
    /// When it started [s].
    pub start_s: f64,
    /// The loop.
    pub primitive: String,
    /// Its amplitude [rad].
    pub amplitude: f64,
    /// Its direction (±1).
    pub direction: f64,
    /// The rotation the model predicted for it [deg].
    pub predicted_deg: f64,
    /// The attitude error after it, measured [deg].
    pub error_after_deg: f64,
    /// The attitude error after it on the controller's model [deg].
    pub commanded_error_after_deg: f64,
    /// The plan it was part of (see [`crate::reorient::sequence::Sequence`]), as planned at its start: the turns about
    /// its loops [deg] (None: no plan needed one, the cycle's loop was the one that leaves the
    /// least error).
    pub plan_deg: Option<[f64; 3]>,
}

/// What the guide did.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// The primitive about the turn's axis.
    pub primitive: String,
    /// Every loop the cycles may use: that one (the Fourier loop optimised about the turn's
    /// axis, or the ellipse where it is not faster), then the best ellipses about world x, y
    /// and z.
    pub loops: Vec<String>,
    /// Its largest amplitude [rad].
    pub max_amplitude: f64,
    /// Its predicted rotation per cycle at that amplitude [deg].
    pub rotation_per_cycle_deg: f64,
    /// A full-amplitude cycle's duration [s].
    pub period_s: f64,
    /// The cycles run.
    pub cycles: Vec<Cycle>,
    /// When `ATT` took over [s] (None: the cycles never ended).
    pub settling_from_s: Option<f64>,
    /// When `VS` joined `ATT`, the pattern in view [s] (None: never, or no VS in the stack).
    pub visual_from_s: Option<f64>,
    /// The commanded posture's largest joint offset from its nominal at the last tick [rad].
    pub posture_from_nominal_rad: f64,
    /// Why the cycles stopped (None: they never did).
    pub stopped_because: Option<String>,
    /// The posture the cycles were played around, when not the nominal.
    pub loop_posture: Option<String>,
    /// When the posture was back at its nominal after the cycles [s] (None: never left it, or
    /// not yet back).
    pub back_at_nominal_s: Option<f64>,
}
