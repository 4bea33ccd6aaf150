//! A run that steps its physics on a second core while it computes the next command (between
//! camera frames, for a stack without a supervisor) writes the time series and the summary of a
//! run that does everything on one, byte for byte: with the default stack, with the legs
//! pushing each other under physical self-collisions (the collision pass left out where no
//! contact can occur), and with SCA.

mod common;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::engine::cosim::{Cosim, Observer};
use floatsim::engine::physics_core::StepAhead;
use floatsim::engine::recorder::Recorder;
use floatsim::report::record::Layout;
use floatsim::scene::SelfCollision;

struct Quiet;
impl Observer for Quiet {}

/// The time series and summary of `scenario`, and the steps the helper ran.
fn run(scenario: &Scenario, when: StepAhead, path: &std::path::Path) -> (Vec<u8>, String, u64) {
    let setup = Setup::new(scenario.clone()).expect("the scenario is valid");
    let layout = Layout::of(&setup);
    let mut cosim = Cosim::new(setup, Recorder::to_file(path, &layout).expect("new file"))
        .expect("the run starts");
    cosim.set_step_ahead(when);
    while cosim.advance(false, &mut Quiet).expect("the run goes on") {}
    let helper = cosim.helper_steps();
    let result = cosim.finish().expect("the run ends");
    let summary = serde_json::to_string(&result.summary).expect("a summary");
    (std::fs::read(path).expect("written"), summary, helper)
}

#[test]
fn the_helper_core_changes_no_byte_of_the_time_series_or_the_summary() {
    let dir = common::tempdir();
    let default = Scenario {
        duration: 2.0,
        images: false,
        ..Scenario::default()
    };
    let cases = [
        ("default", default.clone()),
        (
            // The legs come together at 3.9 s and push each other from then on.
            "legs pushing",
            Scenario {
                duration: 5.0,
                self_collision: Some(SelfCollision::Physical),
                ..default.clone()
            },
        ),
        (
            "SCA",
            Scenario {
                stack: "(VS / P) << (CMC + JOINTS + SCA)".into(),
                self_collision: Some(SelfCollision::Physical),
                ..default.clone()
            },
        ),
    ];
    for (name, scenario) in cases {
        let path = |k: &str| dir.path().join(format!("{name}-{k}.csv"));
        let (one, one_summary, none) = run(&scenario, StepAhead::Never, &path("one"));
        let (two, two_summary, helped) = run(&scenario, StepAhead::Always, &path("two"));
        assert_eq!(none, 0, "{name}");
        // Every tick but the camera's (10 Hz) and the one after the last.
        let ticks = (scenario.duration * 1000.0) as u64;
        assert!(
            helped > ticks * 9 / 10,
            "{name}: {helped} of {ticks} steps helped"
        );
        assert!(one == two, "{name}: the time series differ");
        assert_eq!(one_summary, two_summary, "{name}");
    }
}
