//! `A(q) q̇` on COMAN equals MuJoCo's subtree momentum at hundreds of random states, and the
//! `floatsim cmm` command prints the same matrix.

mod common;

use floatsim::mujoco::Data;
use floatsim::robot::centroidal::{subtree_momentum, CentroidalMomentum};
use floatsim::robot::configuration::Configuration;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};

fn random_state(
    rng: &mut impl Rng,
    robot: &floatsim::robot::parts::Robot,
    nq: usize,
    nv: usize,
) -> (Vec<f64>, DVector<f64>) {
    let mut q = vec![0.0; nq];
    for v in q.iter_mut().take(3) {
        *v = rng.gen_range(-1.0..1.0);
    }
    let quat: Vec<f64> = (0..4).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
    for i in 0..4 {
        q[3 + i] = quat[i] / n;
    }
    for h in &robot.hinges {
        q[h.qpos] = rng.gen_range(h.range.0..=h.range.1);
    }
    (q, DVector::from_fn(nv, |_, _| rng.gen_range(-2.0..2.0)))
}

#[test]
fn a_qdot_equals_mujocos_momentum_at_random_states() {
    let (model, robot) = common::cabin();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2021);
    let mut cmm = CentroidalMomentum::new(robot.base);
    let mut data = Data::new(model.clone());
    let mut worst: f64 = 0.0;
    for _ in 0..300 {
        let (q, qdot) = random_state(&mut rng, &robot, model.nq(), model.nv());
        let cfg = Configuration::new(model.clone(), &q).unwrap();
        let map = cmm.compute(&cfg);
        let h = map.momentum(&qdot);
        data.qpos_mut().copy_from_slice(&q);
        data.qvel_mut().copy_from_slice(qdot.as_slice());
        data.forward();
        data.subtree_vel();
        let truth = subtree_momentum(&data, robot.base);
        let scale = truth.iter().map(|v| v * v).sum::<f64>().sqrt();
        for i in 0..6 {
            let rel = (h[i] - truth[i]).abs() / scale;
            worst = worst.max(rel);
            assert!(
                rel < 1e-9,
                "row {i}: A q̇ = {} vs MuJoCo {} (relative {rel:e})",
                h[i],
                truth[i]
            );
        }
        assert!((map.mass - 32.053860196).abs() < 1e-9);
    }
    println!("largest relative difference over 300 states: {worst:e}");
}

#[test]
fn cmm_command_prints_a_and_h_for_a_state_file() {
    let (model, robot) = common::cabin();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let (q, qdot) = random_state(&mut rng, &robot, model.nq(), model.nv());
    let dir = common::tempdir();
    let state = dir.path().join("state.json");
    std::fs::write(
        &state,
        serde_json::json!({"qpos": q, "qvel": qdot.as_slice()}).to_string(),
    )
    .unwrap();
    let out = common::floatsim(&["cmm", "--state", state.to_str().unwrap()]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let a = v["A"].as_array().unwrap();
    assert_eq!((a.len(), a[0].as_array().unwrap().len()), (6, 35));
    assert_eq!(v["columns"][6], "RHipSag");
    assert_eq!(v["columns"][0], "base_vx");
    let cfg = Configuration::new(model.clone(), &q).unwrap();
    let map = CentroidalMomentum::new(robot.base).compute(&cfg);
    for r in 0..6 {
        for c in 0..35 {
            assert_eq!(a[r][c].as_f64().unwrap(), map.matrix[(r, c)]);
        }
    }
    let h = map.momentum(&qdot);
    assert_eq!(v["h"][3].as_f64().unwrap(), h[3]);
    assert!((v["total_mass"].as_f64().unwrap() - 32.053860196).abs() < 1e-9);
}

#[test]
fn cmm_command_rejects_a_state_of_the_wrong_size() {
    let dir = common::tempdir();
    let state = dir.path().join("state.json");
    std::fs::write(&state, r#"{"qpos": [0, 0, 0, 1, 0, 0, 0], "qvel": [0]}"#).unwrap();
    let out = common::floatsim(&["cmm", "--state", state.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        common::stderr(&out)
            .contains("qpos has 7 numbers and qvel 1, the model needs nq = 36 and nv = 35"),
        "{}",
        common::stderr(&out)
    );
}
