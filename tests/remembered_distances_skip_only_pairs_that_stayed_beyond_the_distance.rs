//! SCA measures the pairs with a mesh in them tick after tick, remembering each one's last exact
//! distance and skipping GJK for a pair that cannot have come closer than the influence distance
//! since. Along random walks of the mesh robot (small steps as a control tick makes, jumps, and
//! the whole robot turning), the pairs it finds within a distance and their distances are the
//! ones found without memory, bit for bit.

mod common;

#[allow(dead_code)]
#[path = "robots/meshbot.rs"]
mod meshbot;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::mujoco::Data;
use floatsim::robot::collision_pairs::{CollisionPairs, PairDistance};
use floatsim::robot::distance_bound::DistanceMemory;
use rand::{Rng, SeedableRng};

fn same(a: &[PairDistance], b: &[PairDistance]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.pair == y.pair
                && x.closest.distance.to_bits() == y.closest.distance.to_bits()
                && x.closest.p1 == y.closest.p1
                && x.closest.p2 == y.closest.p2
                && x.closest.normal == y.closest.normal
        })
}

#[test]
fn the_pairs_within_a_distance_are_the_same_with_and_without_memory() {
    let tmp = common::tempdir();
    let (profile, _, _) = meshbot::write(tmp.path());
    let setup = Setup::new(Scenario {
        robot: Some(profile),
        ..Scenario::default()
    })
    .expect("the mesh robot sets up");
    let model = setup.physics_model.clone();
    let pairs = CollisionPairs::new(&model, setup.robot.base).unwrap();
    assert!(pairs.mesh_distances().is_some());
    let mut data = Data::new(model.clone());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(28);
    let hinges: Vec<(usize, f64, f64)> = setup
        .robot
        .hinges
        .iter()
        .map(|h| (h.qpos, h.range.0, h.range.1))
        .collect();
    let (mut entered, mut left, mut compared) = (0, 0, 0);
    for within in [0.02, 0.06, 0.15] {
        let mut memory = DistanceMemory::default();
        let (mut with, mut without) = (Vec::new(), Vec::new());
        let mut previous: Vec<usize> = Vec::new();
        let mut q: Vec<f64> = data.qpos().to_vec();
        for tick in 0..1500 {
            // Mostly control-tick steps (≤ 5 mrad per joint), now and then a jump.
            let step = if tick % 250 == 249 { 0.8 } else { 0.005 };
            for &(a, lo, hi) in &hinges {
                q[a] = (q[a] + rng.gen_range(-step..step)).clamp(lo, hi);
            }
            // The whole robot turns and drifts: no pair's distance changes by it.
            let angle: f64 = 0.002 * tick as f64;
            let (s, c) = (0.5 * angle).sin_cos();
            q[3..7].copy_from_slice(&[c, 0.0, 0.0, s]);
            q[0] = 0.001 * tick as f64;
            data.qpos_mut().copy_from_slice(&q);
            data.kinematics();
            pairs.within(&data, within, &mut without);
            pairs.within_remembering(&data, within, &mut memory, &mut with);
            assert!(
                same(&with, &without),
                "tick {tick}, within {within} m: with memory {:?}, without {:?}",
                with.iter().map(|p| pairs.name(p.pair)).collect::<Vec<_>>(),
                without
                    .iter()
                    .map(|p| pairs.name(p.pair))
                    .collect::<Vec<_>>()
            );
            let now: Vec<usize> = without.iter().map(|p| p.pair).collect();
            entered += now.iter().filter(|k| !previous.contains(k)).count();
            left += previous.iter().filter(|k| !now.contains(k)).count();
            compared += now.len();
            previous = now;
        }
    }
    // The walks bring pairs into range and out of it again, many times.
    assert!(
        entered > 20 && left > 20 && compared > 1000,
        "{entered} entered, {left} left, {compared} compared"
    );
}
