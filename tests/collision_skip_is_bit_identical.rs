//! Leaving MuJoCo's collision pass out of the steps where no contact can occur changes nothing:
//! with physical self-collisions, the time series (every physics tick: qpos, qvel, the
//! solver's warm start, contacts) is byte for byte the one of a run that collides every step.

mod common;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::engine::collision_skip::CollisionSteps;
use floatsim::engine::cosim::{Cosim, Observer};
use floatsim::engine::recorder::Recorder;
use floatsim::report::record::Layout;
use floatsim::scene::SelfCollision;

struct Quiet;
impl Observer for Quiet {}

/// The time series of `scenario` (one row per physics tick) and its collision steps, with the
/// collision pass at every step or only where a contact can occur.
fn series(
    scenario: &Scenario,
    every_step: bool,
    dir: &std::path::Path,
) -> (Vec<u8>, CollisionSteps) {
    let path = dir.join(if every_step { "every.csv" } else { "skip.csv" });
    let setup = Setup::new(scenario.clone()).expect("the scenario is valid");
    let layout = Layout::of(&setup);
    let mut cosim = Cosim::new(setup, Recorder::to_file(&path, &layout).expect("new file"))
        .expect("the run starts");
    if every_step {
        cosim.collide_every_step();
    }
    while cosim.advance(false, &mut Quiet).expect("the run goes on") {}
    let steps = cosim.collision_steps();
    cosim.finish().expect("the run ends");
    (std::fs::read(&path).expect("written"), steps)
}

fn physical(stack: &str, duration: f64) -> Scenario {
    Scenario {
        stack: stack.into(),
        duration,
        images: false,
        log_rate: Some(1000.0),
        self_collision: Some(SelfCollision::Physical),
        ..Scenario::default()
    }
}

/// The rows whose `contacts` column is not zero.
fn rows_with_contacts(csv: &[u8]) -> usize {
    let mut reader = csv::Reader::from_reader(csv);
    let column = reader
        .headers()
        .expect("a header")
        .iter()
        .position(|h| h == "contacts")
        .expect("a contacts column");
    reader
        .records()
        .filter(|r| r.as_ref().expect("a row")[column] != *"0")
        .count()
}

#[test]
fn legs_that_push_each_other_give_the_same_time_series_as_colliding_every_step() {
    let dir = common::tempdir();
    // The default run: the legs come together at 3.9 s and push each other from then on.
    let scenario = physical("(VS / P) << (CMC + JOINTS)", 6.0);
    let (skip, steps) = series(&scenario, false, dir.path());
    let (every, reference) = series(&scenario, true, dir.path());
    assert_eq!(reference.skipped, 0);
    assert!(
        rows_with_contacts(&every) > 500,
        "the legs touch for more than half a second"
    );
    assert!(
        steps.skipped > 2000 && steps.full > 500,
        "the pass is left out before the legs touch and runs while they do: {steps:?}"
    );
    assert_eq!(steps.full + steps.skipped, reference.full);
    assert!(
        skip == every,
        "the time series differ from the run that collides every step"
    );
}

#[test]
fn reproduces_stacks_with_physical_self_collisions_give_the_same_time_series() {
    let dir = common::tempdir();
    let base = Scenario {
        self_collision: Some(SelfCollision::Physical),
        ..physical("", 3.0)
    };
    for (name, scenario) in floatsim::runs::reproduce::scenarios(&base) {
        let sub = dir.path().join(name);
        std::fs::create_dir(&sub).unwrap();
        let (skip, steps) = series(&scenario, false, &sub);
        let (every, _) = series(&scenario, true, &sub);
        assert!(steps.skipped > 0, "{name}: never left out: {steps:?}");
        assert!(
            skip == every,
            "{name}: the time series differ from the run that collides every step"
        );
    }
}
