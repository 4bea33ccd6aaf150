//! Large reorientations: the curvature bound (`reorient::bound`). The curvature measured by
//! vanishing loops predicts, by Stokes, what a loop of finite size turns; and no loop the search
//! or the optimiser finds turns faster, at the joint speed limit, than the bound for its own
//! hinges within the box it sweeps.

mod common;

use floatsim::reorient::bound::{curvature, curvature_bound};
use floatsim::reorient::fourier::optimise_axes;
use floatsim::reorient::primitive::{search, Primitive, Scored};
use floatsim::robot::configuration::{Configuration, FrameRef};
use floatsim::robot::parts::Hinge;
use nalgebra::Vector3;

#[test]
fn the_curvature_times_the_area_is_a_small_loops_rotation() {
    let (_, model, robot, q0) = common::controller_at_rest();
    let (sag, lat) = (
        robot.hinge("RHipSag").unwrap(),
        robot.hinge("RHipLat").unwrap(),
    );
    let base = Configuration::new(model.clone(), &q0)
        .unwrap()
        .pose(FrameRef::Body(robot.base))
        .rotation;
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        let omega = curvature(&model, &robot, &q0, &[sag, lat], &axis).unwrap();
        assert_eq!(omega[(0, 1)], -omega[(1, 0)]);
        // A circle of radius 0.04 rad about q0, integrated finely on its own.
        let r = 0.04;
        let mut centre = q0.clone();
        centre[sag.qpos] -= r;
        let circle = Primitive::ellipse("circle".into(), &[(sag.qpos, 1.0)], &[(lat.qpos, 1.0)]);
        let world = circle.predict(&model, &robot, &centre, r, 1.0).unwrap();
        let turned = (base.inverse() * world).dot(&axis);
        let stokes = omega[(0, 1)] * std::f64::consts::PI * r * r;
        let scale = (base.inverse() * world).norm();
        assert!(
            (turned - stokes).abs() < 0.05 * scale,
            "{axis:?}: {turned} rad turned, {stokes} by Stokes (of {scale})"
        );
    }
}

/// A loop's hinges and the box of positions it sweeps.
fn swept<'r>(
    l: &Scored,
    robot: &'r floatsim::robot::parts::Robot,
    q0: &[f64],
) -> (Vec<&'r Hinge>, Vec<f64>, Vec<f64>) {
    let hinges: Vec<&Hinge> = l
        .primitive
        .terms
        .iter()
        .map(|t| robot.hinge_at(t.qpos).unwrap())
        .collect();
    let (mut lo, mut hi): (Vec<f64>, Vec<f64>) =
        hinges.iter().map(|h| (q0[h.qpos], q0[h.qpos])).unzip();
    let mut q = q0.to_vec();
    for k in 0..=256 {
        l.primitive
            .posture(q0, l.amplitude, 1.0, k as f64 / 256.0, &mut q);
        for (i, h) in hinges.iter().enumerate() {
            lo[i] = lo[i].min(q[h.qpos]);
            hi[i] = hi[i].max(q[h.qpos]);
        }
    }
    (hinges, lo, hi)
}

#[test]
fn no_loop_turns_faster_than_the_bound_for_its_hinges_and_box() {
    let (setup, model, robot, q0) = common::controller_at_rest();
    let ellipses = search(&model, &robot, &q0, 0.5).unwrap();
    let limit = setup.scenario.max_joint_velocity;
    let limits = common::default_loop_limits(&setup);
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let optimised = optimise_axes(&model, &robot, &q0, &ellipses, &axes, limits).unwrap();
    for (axis, o) in axes.iter().zip(&optimised) {
        // The two fastest ellipses about the axis and the optimised loop.
        let mut loops = floatsim::reorient::primitive::ranked(&ellipses, axis);
        loops.truncate(2);
        loops.push(o.scored.clone());
        for l in &loops {
            let (hinges, lo, hi) = swept(l, &robot, &q0);
            let bound =
                curvature_bound(&model, &robot, &q0, &hinges, &lo, &hi, axis, limit).unwrap();
            // The loop's cycle with its fastest joint at the limit.
            let period = l.primitive.peak_speed(l.amplitude, 1.0) / limit;
            let rate = l.rotation.dot(axis).abs() / period;
            println!(
                "{axis:?} {}: {:.3}°/s, bound {:.3}°/s (κ {:.3} in {}|{}, R {:.3}, u {:.2})",
                l.primitive.name,
                rate.to_degrees(),
                bound.rate.to_degrees(),
                bound.curvature,
                bound.plane.0,
                bound.plane.1,
                bound.radius,
                bound.speed
            );
            assert!(
                rate <= bound.rate,
                "{}: {:.3}°/s above its bound {:.3}°/s",
                l.primitive.name,
                rate.to_degrees(),
                bound.rate.to_degrees()
            );
        }
    }
}
