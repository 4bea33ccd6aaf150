//! Large reorientations: the loop chosen about each world axis turns the base at least as fast
//! (about the axis, less what it turns off it, per second at the guide's joint speed) as the
//! fastest two-hinge ellipse the optimisation starts from; where it is a Fourier loop (at least
//! about one axis), it stays inside every joint's range (less the margin) and beyond the SCA
//! safety distance at every step of its cycle, which the ellipses do not.

mod common;

use floatsim::config::scenario::ReorientSettings;
use floatsim::reorient::fourier::{optimise_axes, rate, RANGE_MARGIN};
use floatsim::reorient::primitive::search;
use floatsim::robot::collision_pairs::CollisionPairs;
use nalgebra::Vector3;

#[test]
fn each_axis_loop_is_as_fast_as_its_ellipse_and_a_fourier_loop_keeps_ranges_and_sca() {
    let (setup, model, robot, q0) = common::controller_at_rest();
    let settings = ReorientSettings::default();
    let speed = setup.scenario.max_joint_velocity * settings.speed_fraction;
    let limits = common::default_loop_limits(&setup);
    let searched = search(&model, &robot, &q0, settings.max_amplitude).unwrap();
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let found = optimise_axes(&model, &robot, &q0, &searched, &axes, limits).unwrap();
    let pairs = CollisionPairs::new(&model, robot.base).unwrap();
    let mut fourier = 0;
    for (axis, o) in axes.iter().zip(&found) {
        let (mine, theirs) = (rate(&o.scored, axis, speed), rate(&o.ellipse, axis, speed));
        assert!(
            mine >= theirs,
            "{axis:?}: {} at {:.2}°/s, slower than {} at {:.2}°/s",
            o.scored.primitive.name,
            mine.to_degrees(),
            o.ellipse.primitive.name,
            theirs.to_degrees()
        );
        let l = &o.scored;
        if l.primitive == o.ellipse.primitive {
            continue;
        }
        fourier += 1;
        assert!(
            l.primitive
                .fits(&robot, &q0, l.amplitude, RANGE_MARGIN - 1e-9),
            "{}: leaves a range",
            l.primitive.name
        );
        // The self-distance along the cycle as the prediction integrates it.
        let mut nearest = f64::INFINITY;
        l.primitive
            .predict_with(&model, &robot, &q0, l.amplitude, 1.0, 400, |cfg| {
                nearest = nearest.min(pairs.nearest_distance(cfg.data()).unwrap());
            })
            .unwrap();
        assert!(
            nearest >= limits.safety_distance,
            "{}: links {:.1} mm apart, inside the SCA safety distance",
            l.primitive.name,
            1e3 * nearest
        );
        // The period the guide gives it keeps every joint below the allowed speed.
        let period = l.primitive.period(l.amplitude, speed);
        assert!(l.primitive.peak_speed(l.amplitude, period) <= speed * (1.0 + 1e-9));
    }
    assert!(fourier >= 1, "no axis has a Fourier loop that fits");
}
