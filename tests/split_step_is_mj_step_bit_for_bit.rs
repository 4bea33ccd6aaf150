//! `mj_step` cut in three around the controller (`Data::begin_step`, `forward_to_velocity`,
//! `finish_step`) gives the state `mj_step` gives, bit for bit: qpos, qvel, the solver's warm
//! start, the accelerations and the contacts, step after step, on the physics of a default run
//! (physical self-collisions), whether the collision pass runs or is left out on the twin.

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::mujoco::{CollisionFreeTwin, Data};

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Everything a step hands on, as bits.
fn state(d: &Data) -> Vec<u64> {
    let mut out = bits(&[d.time()]);
    for part in [d.qpos(), d.qvel(), d.qacc_warmstart(), d.qacc()] {
        out.extend(bits(part));
    }
    for c in d.contacts() {
        out.extend([c.geom1 as u64, c.geom2 as u64, c.dist.to_bits()]);
    }
    out
}

/// The default run's physics at t = 0, its joints swinging so that the legs meet.
fn physics() -> Data {
    let setup = Setup::new(Scenario::default()).expect("the default scenario is valid");
    let mut d = setup.physics;
    for (k, h) in setup.robot.hinges.iter().enumerate() {
        d.qvel_mut()[h.dof] = if k % 2 == 0 { 2.0 } else { -2.0 };
        d.ctrl_mut()[h.actuator] = if k % 3 == 0 { 0.3 } else { -0.2 };
    }
    d
}

#[test]
fn the_three_parts_give_mj_steps_state_bit_for_bit() {
    let mut whole = physics();
    let mut split = whole.clone();
    let mut touching = 0;
    for k in 0..3000 {
        whole.step();
        split.begin_step();
        split.forward_to_velocity(None);
        split.finish_step(None);
        touching += usize::from(!whole.contacts().is_empty());
        assert_eq!(state(&whole), state(&split), "step {k}");
    }
    assert!(touching > 100, "links touched at only {touching} steps");
}

#[test]
fn the_command_set_between_the_parts_is_the_one_the_step_applies() {
    let mut whole = physics();
    let mut split = whole.clone();
    for k in 0..500 {
        let command = 0.5 * (k as f64 * 0.01).sin();
        split.begin_step();
        split.forward_to_velocity(None);
        // The controller commands after the forward pass up to the velocity stage.
        split.ctrl_mut().fill(command);
        split.finish_step(None);
        whole.ctrl_mut().fill(command);
        whole.step();
        assert_eq!(state(&whole), state(&split), "step {k}");
    }
}

#[test]
fn the_parts_on_the_twin_give_the_twins_step_bit_for_bit() {
    let mut whole = physics();
    let twin = CollisionFreeTwin::of(whole.model_arc());
    let mut split = whole.clone();
    for k in 0..1000 {
        whole.step_without_collisions(&twin);
        split.begin_step();
        split.forward_to_velocity(Some(&twin));
        split.finish_step(Some(&twin));
        assert_eq!(state(&whole), state(&split), "step {k}");
    }
}
