//! Large reorientations: at the loop posture (arms forward, legs straight), the loops about the
//! base's y (pitch) and x (roll) turn faster on the controller's model than the nominal
//! posture's fastest ellipses, and no pair of links along them ever closes faster than `SCA`'s
//! damper allows, so the QP does not bend them in a run; the nominal's pitch ellipse does not
//! meet the damper (its thigh closes on the waist).

mod common;

use floatsim::config::scenario::ReorientSettings;
use floatsim::reorient::damper::clearance;
use floatsim::reorient::fourier::{rate, SCA_MARGIN};
use floatsim::reorient::plan::{damper_of, posture_loops};
use floatsim::reorient::posture::ARMS_FORWARD;
use floatsim::reorient::primitive::{ranked, search};
use floatsim::robot::collision_pairs::CollisionPairs;
use nalgebra::Vector3;

#[test]
fn the_posture_loops_beat_the_nominal_ellipses_and_respect_the_damper() {
    let (setup, model, robot, q0) = common::controller_at_rest();
    let settings = ReorientSettings::default();
    let speed = setup.scenario.max_joint_velocity * settings.speed_fraction;
    let limits = common::default_loop_limits(&setup);
    let damper = damper_of(&setup);
    let pairs = CollisionPairs::new(&model, robot.base).unwrap();
    let q = ARMS_FORWARD
        .apply(&robot, &q0)
        .expect("COMAN has the posture's joints");
    let nominal = search(&model, &robot, &q0, settings.max_amplitude).unwrap();
    for (name, axis, at_least_deg_s) in [("pitch", Vector3::y(), 1.2), ("roll", Vector3::x(), 1.2)]
    {
        let p = posture_loops(&model, &robot, &q, &axis, limits, &damper)
            .unwrap()
            .unwrap_or_else(|| panic!("{name}: no safe loop at the posture"));
        let l = &p.optimised.scored;
        // Its rate along the axis (not less what it turns off it: a roll loop there leans
        // toward the vertical, and the guide plays it conjugated by a pitch).
        let period = l.primitive.period(l.amplitude, speed);
        let along = l.rotation.dot(&axis).abs().to_degrees() / period;
        let ellipse = &ranked(&nominal, &axis)[0];
        let theirs = ellipse.rotation.dot(&axis).abs().to_degrees()
            / ellipse.primitive.period(ellipse.amplitude, speed);
        assert!(
            along >= at_least_deg_s && along > theirs,
            "{name}: {} turns {along:.2}°/s about the axis, the nominal's {} {theirs:.2}°/s",
            l.primitive.name,
            ellipse.primitive.name
        );
        assert!(
            rate(l, &axis, speed) > 0.0,
            "{name}: turns more off the axis than along it"
        );
        let c = clearance(
            &l.primitive,
            &model,
            &robot,
            &pairs,
            &q,
            l.amplitude,
            1.0,
            period,
            &damper,
        )
        .unwrap();
        assert!(
            c.respected(&damper, SCA_MARGIN),
            "{name}: {} meets SCA's damper: {c:?}",
            l.primitive.name
        );
    }
    // The check can fail: the nominal's pitch ellipse closes the thigh on the waist too fast.
    let ellipse = &ranked(&nominal, &Vector3::y())[0];
    let period = ellipse.primitive.period(ellipse.amplitude, speed);
    let c = clearance(
        &ellipse.primitive,
        &model,
        &robot,
        &pairs,
        &q0,
        ellipse.amplitude,
        1.0,
        period,
        &damper,
    )
    .unwrap();
    assert!(
        !c.respected(&damper, SCA_MARGIN) && c.pair.as_deref().is_some_and(|p| p.contains("Waist")),
        "{}: {c:?}",
        ellipse.primitive.name
    );
}
