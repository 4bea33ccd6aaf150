//! Free flight conserves momentum in MuJoCo with the chosen integrator (RK4 at 1 ms), while the
//! robot still rotates; Euler at the same step drifts by orders of magnitude more.

mod common;

use std::sync::Arc;

use floatsim::mujoco::{Data, Model, ObjectId};
use floatsim::robot::centroidal::subtree_momentum;
use floatsim::robot::frames::isometry_from_pos_quat;
use floatsim::robot::parts::Robot;
use floatsim::scene;
use nalgebra::Vector3;

/// The largest momentum drift, CoM drift, a limb's momentum scale and the base rotation of a 5 s all-joint sine test.
struct Drift {
    linear: f64,
    angular: f64,
    com_m: f64,
    limb_linear: f64,
    limb_angular: f64,
    base_rotation_deg: f64,
}

/// Phase of a joint: the same for left and right joints of one kind, so the legs do not collide.
fn phase(name: &str) -> f64 {
    let kind = name.trim_start_matches(['L', 'R']);
    (kind.bytes().map(|b| b as u32).sum::<u32>() % 17) as f64 * 0.37
}

fn sine_test(model: Arc<Model>, seconds: f64) -> Drift {
    let robot = Robot::coman(model.clone()).unwrap();
    let mut d = Data::new(model.clone());
    d.reset_to_key(robot.initial_key).unwrap();
    d.forward();
    let q0 = d.qpos().to_vec();
    let base = robot.base.index();
    let measure = |d: &mut Data| {
        d.kinematics();
        d.com_pos();
        d.com_vel();
        d.subtree_vel();
    };
    measure(&mut d);
    let com0 = Vector3::from_column_slice(&d.subtree_com()[3 * base..3 * base + 3]);
    let rot0 = isometry_from_pos_quat(&q0[0..3], &q0[3..7]).rotation;
    let limbs: Vec<usize> = ["RShp", "LShp", "RHipMot", "LHipMot"]
        .iter()
        .map(|n| model.body(n).unwrap().index())
        .collect();
    let mut out = Drift {
        linear: 0.0,
        angular: 0.0,
        com_m: 0.0,
        limb_linear: 0.0,
        limb_angular: 0.0,
        base_rotation_deg: 0.0,
    };
    let steps = (seconds / model.timestep()).round() as usize;
    for k in 0..steps {
        let t = k as f64 * model.timestep();
        // Smooth start from rest: the reference's velocity is zero at t = 0.
        let ramp = if t < 1.0 {
            0.5 * (1.0 - (std::f64::consts::PI * t).cos())
        } else {
            1.0
        };
        for h in &robot.hinges {
            let r = q0[h.qpos]
                + ramp * 0.3 * (2.0 * std::f64::consts::PI * 0.5 * t + phase(&h.name)).sin();
            d.ctrl_mut()[h.actuator] = r.clamp(h.range.0, h.range.1);
        }
        d.step();
        measure(&mut d);
        let h = subtree_momentum(&d, robot.base);
        let (p, l) = (
            h.fixed_rows::<3>(0).into_owned(),
            h.fixed_rows::<3>(3).into_owned(),
        );
        let com = Vector3::from_column_slice(&d.subtree_com()[3 * base..3 * base + 3]);
        out.linear = out.linear.max(p.norm());
        out.angular = out.angular.max(l.norm());
        out.com_m = out.com_m.max((com - com0).norm());
        for &b in &limbs {
            let m = model.body_subtreemass()[b];
            let pl = Vector3::from_column_slice(&d.subtree_linvel()[3 * b..3 * b + 3]) * m;
            let cl = Vector3::from_column_slice(&d.subtree_com()[3 * b..3 * b + 3]);
            let ll = Vector3::from_column_slice(&d.subtree_angmom()[3 * b..3 * b + 3])
                + (cl - com).cross(&pl);
            out.limb_linear = out.limb_linear.max(pl.norm());
            out.limb_angular = out.limb_angular.max(ll.norm());
        }
        let q = d.qpos();
        let rot = isometry_from_pos_quat(&q[0..3], &q[3..7]).rotation;
        out.base_rotation_deg = out
            .base_rotation_deg
            .max((rot * rot0.inverse()).angle().to_degrees());
    }
    out
}

#[test]
fn rk4_at_one_millisecond_conserves_momentum_while_the_robot_rotates() {
    let (model, _) = common::cabin();
    assert_eq!(model.integrator(), "RK4");
    assert_eq!(model.timestep(), 0.001);
    let d = sine_test(model, 5.0);
    println!(
        "RK4 1 ms: |p| ≤ {:.2e} N·s, |L| ≤ {:.2e} N·m·s, CoM drift {:.2e} m; limb scale {:.3} N·s, {:.3} N·m·s; base turned {:.1}°",
        d.linear, d.angular, d.com_m, d.limb_linear, d.limb_angular, d.base_rotation_deg
    );
    assert!(
        d.limb_linear > 0.1 && d.limb_angular > 0.05,
        "the limbs really move"
    );
    assert!(
        d.linear < 1e-5 * d.limb_linear,
        "linear momentum {:.3e} vs scale {:.3e}",
        d.linear,
        d.limb_linear
    );
    assert!(
        d.angular < 1e-5 * d.limb_angular,
        "angular momentum {:.3e} vs scale {:.3e}",
        d.angular,
        d.limb_angular
    );
    assert!(d.com_m < 10e-6, "CoM drift {} m", d.com_m);
    assert!(
        d.base_rotation_deg > 5.0,
        "the base rotates by conservation of momentum: {}°",
        d.base_rotation_deg
    );
}

#[test]
fn eulers_default_step_drifts_orders_of_magnitude_more() {
    let files: Vec<(&str, String)> = scene::builtin_files()
        .iter()
        .map(|(n, s)| {
            (
                *n,
                s.replace(r#"integrator="RK4""#, r#"integrator="Euler""#),
            )
        })
        .collect();
    let refs: Vec<(&str, &str)> = files.iter().map(|(n, s)| (*n, s.as_str())).collect();
    let model = Arc::new(Model::from_memory("space_vehicle.xml", &refs).unwrap());
    assert_eq!(model.integrator(), "Euler");
    let d = sine_test(model, 5.0);
    println!(
        "Euler 1 ms: |p| ≤ {:.2e} N·s, |L| ≤ {:.2e} N·m·s, CoM drift {:.2e} m",
        d.linear, d.angular, d.com_m
    );
    assert!(
        d.linear > 1e-4,
        "Euler's drift {:.3e} N·s is what RK4 avoids",
        d.linear
    );
}
