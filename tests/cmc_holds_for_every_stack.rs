//! Every stack with CMC gives `A q̇* = 0` to 1e-8 on COMAN, and JOINTS bounds hold, when the
//! camera sees the pattern far from where it should be (the start of the experiment).

mod common;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::control::context::Observation;
use floatsim::robot::centroidal::CentroidalMomentum;

fn observation_at_start(setup: &Setup) -> Observation {
    // The features the camera sees at t = 0: the pattern's projection from the initial pose.
    let g = &setup.goal;
    let points = g.dots_world.map(|d| {
        setup
            .camera
            .project(&g.world_from_optical_initial, &d)
            .unwrap()
    });
    Observation {
        features: Some(floatsim::control::tasks::visual_servo::FeatureMeasurement {
            points: points.map(|p| p.0),
            depths: points.map(|p| p.1),
        }),
        ..Default::default()
    }
}

#[test]
fn a_qdot_is_zero_and_bounds_hold_for_every_stack_with_cmc() {
    for stack in [
        "VS << (CMC + JOINTS)",
        "(VS / P) << (CMC + JOINTS)",
        "(VS + 0.5*P) << (CMC + JOINTS)",
        "P << CMC",
    ] {
        let mut setup = Setup::new(Scenario {
            stack: stack.into(),
            ..Scenario::default()
        })
        .unwrap();
        let obs = observation_at_start(&setup);
        let robot = setup.robot.clone();
        let dt = setup.clock.control_dt();
        for tick in 0..200 {
            let q = setup.controller.configuration().qpos().to_vec();
            let cmd = setup
                .controller
                .step(&obs)
                .unwrap_or_else(|e| panic!("{stack}: {e}"));
            let cfg =
                floatsim::robot::configuration::Configuration::new(setup.physics_model.clone(), &q)
                    .unwrap();
            let h = CentroidalMomentum::new(robot.base)
                .compute(&cfg)
                .momentum(&cmd.qdot);
            assert!(
                h.norm() < 1e-8,
                "{stack} tick {tick}: ‖A q̇*‖ = {:e}",
                h.norm()
            );
            if stack.contains("JOINTS") {
                for j in &robot.hinges {
                    let v = cmd.qdot[j.dof];
                    assert!(v.abs() <= 1.0 + 1e-7, "{stack}: {} velocity {v}", j.name);
                    let next = q[j.qpos] + v * dt;
                    assert!(
                        next >= j.range.0 - 1e-9 && next <= j.range.1 + 1e-9,
                        "{stack}: {} leaves its range",
                        j.name
                    );
                }
            }
        }
    }
}

#[test]
fn without_cmc_the_controller_commands_base_motion_that_breaks_momentum() {
    let mut setup = Setup::new(Scenario {
        stack: "VS << JOINTS".into(),
        ..Scenario::default()
    })
    .unwrap();
    let obs = observation_at_start(&setup);
    let cmd = setup.controller.step(&obs).unwrap();
    let base_twist = cmd.qdot.rows(0, 6).norm();
    assert!(
        base_twist > 1e-3,
        "S_VS commands the floating base directly: {base_twist}"
    );
    assert!(
        cmd.momentum.norm() > 1e-3,
        "and its command carries momentum: {}",
        cmd.momentum.norm()
    );
}
