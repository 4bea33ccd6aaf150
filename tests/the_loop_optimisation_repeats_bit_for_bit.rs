//! Large reorientations: the loop optimisation is deterministic (fixed simplex, fixed iteration
//! counts): the same inputs give the same loop, coefficient for coefficient, bit for bit.

mod common;

use floatsim::config::scenario::ReorientSettings;
use floatsim::reorient::fourier::{optimise, Limits};
use floatsim::reorient::primitive::{ranked, search};
use nalgebra::Vector3;

#[test]
fn two_optimisations_of_the_pitch_loop_give_the_same_bits() {
    let (setup, model, robot, q0) = common::controller_at_rest();
    let settings = ReorientSettings::default();
    let limits = Limits {
        speed: setup.scenario.max_joint_velocity * settings.speed_fraction,
        max_amplitude: settings.max_amplitude,
        safety_distance: setup.scenario.sca_safety_distance,
    };
    let axis = Vector3::y();
    let r = ranked(
        &search(&model, &robot, &q0, settings.max_amplitude).unwrap(),
        &axis,
    );
    // Few iterations: the claim is about repeatability, not about the optimum.
    let run = || optimise(&model, &robot, &q0, &r, &axis, limits, 40).unwrap();
    let (a, b) = (run(), run());
    assert!(a.evaluations > 40, "{}", a.evaluations);
    assert_eq!(a.scored.primitive, b.scored.primitive);
    assert_eq!(a.scored.amplitude.to_bits(), b.scored.amplitude.to_bits());
    let bits = |v: &Vector3<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.scored.rotation), bits(&b.scored.rotation));
    assert_eq!(a.inner_rate.to_bits(), b.inner_rate.to_bits());
}
