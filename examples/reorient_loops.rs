//! The loops of a reorientation on COMAN's controller model: for world x, y and z, today's best
//! two-hinge ellipse and the optimised Fourier loop, with their rotation per cycle and per
//! second at the guide's speed, in the physics' servos, and the nearest pair of links along it
//! (`cargo run --release --example reorient_loops`; `ITERATIONS=N` and `MAX_AMPLITUDE=A` [rad]
//! change the optimisation's iterations per run and the largest amplitude).

use std::time::Instant;

use floatsim::config::scenario::{ReorientSettings, Scenario};
use floatsim::config::setup::Setup;
use floatsim::reorient::fourier::{optimise, Limits};
use floatsim::reorient::primitive::{ranked, search, Scored};
use floatsim::robot::parts::Robot;
use nalgebra::Vector3;

fn main() -> anyhow::Result<()> {
    let setup = Setup::new(Scenario {
        images: false,
        ..Scenario::default()
    })?;
    let model = setup.controller.model().clone();
    let robot = Robot::new(model.clone(), &setup.robot.names)?;
    let q0 = setup.controller.configuration().qpos().to_vec();
    let mut settings = ReorientSettings::default();
    if let Some(a) = std::env::var("MAX_AMPLITUDE")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        settings.max_amplitude = a;
    }
    let speed = setup.scenario.max_joint_velocity * settings.speed_fraction;
    let searched = search(&model, &robot, &q0, settings.max_amplitude)?;
    let limits = Limits {
        speed,
        max_amplitude: settings.max_amplitude,
        safety_distance: setup.scenario.sca_safety_distance,
    };
    let pairs = floatsim::robot::collision_pairs::CollisionPairs::new(&model, robot.base)?;
    println!(
        "{} pairs, nearest at the posture {:?} m",
        pairs.len(),
        pairs.nearest_distance(setup.controller.configuration().data())
    );
    let iterations = std::env::var("ITERATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(floatsim::reorient::fourier::ITERATIONS);
    let show =
        |what: &str, s: &Scored, axis: &Vector3<f64>| {
            let period = s.primitive.period(s.amplitude, speed);
            let along = s.rotation.dot(axis).to_degrees();
            println!(
            "  {what}: {} amplitude {:.3}: {along:.2}°/cycle ({:.2}° off), {period:.2} s, {:.2}°/s",
            s.primitive.name,
            s.amplitude,
            (s.rotation - s.rotation.dot(axis) * axis).norm().to_degrees(),
            along.abs() / period
        );
        };
    for (name, axis) in [
        ("x", Vector3::x()),
        ("y", Vector3::y()),
        ("z", Vector3::z()),
    ] {
        let t = Instant::now();
        let r = ranked(&searched, &axis);
        let o = optimise(&model, &robot, &q0, &r, &axis, limits, iterations)?;
        println!(
            "{name}: {} evaluations, {:.1} s, inner rate {:.2}°/s",
            o.evaluations,
            t.elapsed().as_secs_f64(),
            o.inner_rate.to_degrees()
        );
        show("ellipse", &o.ellipse, &axis);
        show("optimised", &o.scored, &axis);
        for (what, l) in [("ellipse", &o.ellipse), ("optimised", &o.scored)] {
            let mut nearest = f64::INFINITY;
            l.primitive
                .predict_with(&model, &robot, &q0, l.amplitude, 1.0, 400, |cfg| {
                    nearest =
                        nearest.min(pairs.nearest_distance(cfg.data()).unwrap_or(f64::INFINITY));
                })?;
            println!(
                "  {what}: nearest pair along the cycle {:.1} mm",
                1e3 * nearest
            );
            let period = l.primitive.period(l.amplitude, speed);
            let m =
                l.primitive
                    .measure(&setup.physics, &setup.robot, &q0, l.amplitude, 1.0, period);
            println!(
                "  {what} in the physics' servos: {:.2}°/cycle about the axis, {:.2}° off",
                m.dot(&axis).to_degrees(),
                (m - m.dot(&axis) * axis).norm().to_degrees()
            );
        }
        if let Some(q) = floatsim::reorient::posture::ARMS_FORWARD.apply(&robot, &q0) {
            let damper = floatsim::reorient::plan::damper_of(&setup);
            if let Some(p) =
                floatsim::reorient::plan::posture_loops(&model, &robot, &q, &axis, limits, &damper)?
            {
                let s = &p.optimised.scored;
                show("at the loop posture", s, &axis);
                let period = s.primitive.period(s.amplitude, speed);
                let c = floatsim::reorient::damper::clearance(
                    &s.primitive,
                    &model,
                    &robot,
                    &pairs,
                    &q,
                    s.amplitude,
                    1.0,
                    period,
                    &damper,
                )?;
                println!(
                    "  at the loop posture: nearest pair {:.1} mm ({}), closing {:.1} mm/s faster than SCA allows",
                    1e3 * c.nearest,
                    c.pair.as_deref().unwrap_or("none"),
                    1e3 * c.excess_closing
                );
            }
        }
    }
    Ok(())
}
