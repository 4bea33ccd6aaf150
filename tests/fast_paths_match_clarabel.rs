//! The exact fast paths (equality-only optimum, warm-started active set) solve the experiment's
//! own QPs at least as well as clarabel, tick after tick, for every paper stack.

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::control::context::Observation;
use floatsim::control::qp::{ActiveSet, QpOptions, SolvePath};
use floatsim::control::tasks::visual_servo::FeatureMeasurement;

#[test]
fn fast_paths_reach_clarabels_optimum_on_the_experiments_qps() {
    let clarabel = QpOptions {
        fast_path: false,
        ..QpOptions::default()
    };
    for stack in [
        "VS << JOINTS",
        "VS << (CMC + JOINTS)",
        "(VS / P) << (CMC + JOINTS)",
        "VS << (CONT + JOINTS)",
    ] {
        // A high VS gain drives joints into their velocity limits, so bounds become active.
        let mut setup = Setup::new(Scenario {
            stack: stack.into(),
            vs_gain: 8.0,
            ..Scenario::default()
        })
        .unwrap();
        let g = &setup.goal;
        let p = g.dots_world.map(|d| {
            setup
                .camera
                .project(&g.world_from_optical_initial, &d)
                .unwrap()
        });
        let obs = Observation {
            features: Some(FeatureMeasurement {
                points: p.map(|x| x.0),
                depths: p.map(|x| x.1),
            }),
            ..Default::default()
        };
        let mut warm: Vec<ActiveSet> = Vec::new();
        let mut paths = std::collections::BTreeMap::new();
        for tick in 0..500 {
            let problems = setup.controller.level_problems(&obs).unwrap();
            warm.resize(problems.len(), ActiveSet::default());
            for (level, problem) in problems.iter().enumerate() {
                let ours = problem
                    .solve_warm(&QpOptions::default(), &mut warm[level])
                    .unwrap();
                let reference = problem.solve(&clarabel).unwrap();
                *paths.entry(format!("{:?}", ours.path)).or_insert(0) += 1;
                let cost = |x: &nalgebra::DVector<f64>| {
                    0.5 * x.dot(&(&problem.hessian * x)) + problem.gradient.dot(x)
                };
                let (a, b) = (cost(&ours.x), cost(&reference.x));
                assert!(
                    a <= b + 1e-9 * b.abs().max(1.0),
                    "{stack} tick {tick} level {level}: cost {a} vs clarabel {b}"
                );
                let cx = &problem.constraints * &ours.x;
                for i in 0..cx.len() {
                    let (l, u) = (problem.lower[i], problem.upper[i]);
                    assert!(
                        cx[i] >= l - 1e-8 * (1.0 + l.abs()) && cx[i] <= u + 1e-8 * (1.0 + u.abs()),
                        "{stack}: row {i} violated"
                    );
                }
                // No distance check: with ε = 1e-3 the cost is flat enough that clarabel's point,
                // optimal to its gap tolerance, can sit ~1e-2 from the exact optimum.
            }
            setup.controller.step(&obs).unwrap();
        }
        println!("{stack}: {paths:?}");
        assert!(
            paths.contains_key(&format!("{:?}", SolvePath::ActiveSet)),
            "{stack}: the active-set path is exercised ({paths:?})"
        );
        let fallbacks = paths
            .get(&format!("{:?}", SolvePath::Clarabel))
            .copied()
            .unwrap_or(0);
        assert!(
            fallbacks * 20 < paths.values().sum::<usize>(),
            "{stack}: clarabel is a rare fallback ({paths:?})"
        );
    }
}
