//! Large reorientations: the bound printed beside the rate achieved (the highest rotation rate
//! about an axis the loops reach at the joint speed limit: every ellipse searched and the
//! Fourier loop optimised about the axis) is above the rate of every loop's cycle as the guide
//! runs it, and scales with the speed limit.

mod common;

use floatsim::config::scenario::ReorientSettings;
use floatsim::reorient::fourier::{optimise_axes, Limits};
use floatsim::reorient::primitive::{bound_rate, search};
use nalgebra::Vector3;

#[test]
fn the_bound_is_above_every_cycles_rate_and_scales_with_the_speed_limit() {
    let (setup, model, robot, q0) = common::controller_at_rest();
    let ellipses = search(&model, &robot, &q0, 0.5).unwrap();
    let limit = setup.scenario.max_joint_velocity;
    let speed = limit * ReorientSettings::default().speed_fraction;
    let limits = Limits {
        speed,
        max_amplitude: 0.5,
        safety_distance: setup.scenario.sca_safety_distance,
    };
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let optimised = optimise_axes(&model, &robot, &q0, &ellipses, &axes, limits).unwrap();
    for (axis, o) in axes.into_iter().zip(optimised) {
        let mut searched = ellipses.clone();
        searched.push(o.scored.clone());
        let bound = bound_rate(&searched, &axis, limit);
        assert!(bound.to_degrees() > 1.0, "{axis:?}: {bound}");
        let mut best: f64 = 0.0;
        for l in &searched {
            // The guide's cycle: its peak joint speed at the allowed fraction of the limit.
            let period = l.primitive.period(l.amplitude, speed);
            let rate = l.rotation.dot(&axis).abs() / period;
            assert!(
                rate <= bound,
                "{}: {:.2}°/s above the bound {:.2}°/s",
                l.primitive.name,
                rate.to_degrees(),
                bound.to_degrees()
            );
            best = best.max(rate);
        }
        // The fastest cycle runs at the speed fraction and ramps from rest: not far below.
        assert!(best > 0.5 * bound, "{axis:?}: {best} against {bound}");
        let half = bound_rate(&searched, &axis, 0.5 * limit);
        assert!((half - 0.5 * bound).abs() < 1e-12 * bound, "{half} {bound}");
    }
}
