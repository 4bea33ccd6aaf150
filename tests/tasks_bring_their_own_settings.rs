//! A task is one file and one registry entry (issue 22): `COM` (src/control/tasks/center_of_mass.rs)
//! has two parameters of its own, read from `[task.COM]`, checked when the config is read, and
//! it drives the controller's CoM to its target as `ċ = λ (c_d − c)` says.

mod common;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::control::context::Observation;

fn com_scenario(table: &str) -> Result<Scenario, String> {
    Scenario::from_toml(&format!(
        "stack = \"COM << JOINTS\"\nduration = 1.0\n[task.COM]\n{table}\n"
    ))
}

#[test]
fn com_takes_the_controllers_com_to_its_target_at_its_gain() {
    // The CoM at the start, on the controller's model (MuJoCo's subtree_com).
    let probe = Setup::new(com_scenario("gain = 2.0\ntarget = [0.0, 0.0, 0.0]").expect("parses"))
        .expect("builds");
    let c0 = probe
        .controller
        .configuration()
        .com(probe.controller.robot().base);
    let target = [c0[0] + 0.03, c0[1] - 0.02, c0[2] + 0.01];
    let mut setup =
        Setup::new(com_scenario(&format!("gain = 2.0\ntarget = {target:?}")).expect("parses"))
            .expect("builds");
    let base = setup.controller.robot().base;
    let dt = setup.clock.control_dt();
    let error = |s: &Setup| {
        let c = s.controller.configuration().com(base);
        (0..3)
            .map(|i| (target[i] - c[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let e0 = error(&setup);
    assert!((e0 - 0.0374).abs() < 1e-3, "initial error {e0}");
    let obs = Observation::default();
    let ticks = (1.0 / dt).round() as usize;
    for _ in 0..ticks {
        setup.controller.step(&obs).expect("solves");
    }
    // ė = −λ e: after 1 s at λ = 2 the error is e^−2 of what it was (ε and the discrete
    // integration make it a little slower, not faster).
    let ratio = error(&setup) / e0;
    let expected = (-2.0f64).exp();
    assert!(
        ratio > expected * 0.98 && ratio < expected * 1.05,
        "after 1 s the CoM error is {ratio:.4} of the initial one, expected e^-2 = {expected:.4}"
    );
}

#[test]
fn com_parameters_are_checked_when_the_config_is_read() {
    let refused = |table: &str| {
        let s = com_scenario(table).expect("parses as TOML");
        s.validate().expect_err("refused").to_string()
    };
    let e = refused("gian = 2.0\ntarget = [0.0, 0.0, 0.5]");
    assert!(e.contains("[task.COM]") && e.contains("gian"), "{e}");
    let e = refused("gain = 2.0");
    assert!(e.contains("target"), "{e}");
    let e = refused("gain = -1.0\ntarget = [0.0, 0.0, 0.5]");
    assert!(e.contains("COM") && e.contains("-1"), "{e}");
    let unknown = Scenario::from_toml("[task.CMO]\ngain = 1.0\n").unwrap();
    let e = unknown.validate().unwrap_err().to_string();
    assert!(
        e.contains("CMO") && e.contains("COM"),
        "names the task and the known ones: {e}"
    );
    // A paper task's table may not say again what a flat key says.
    let twice = Scenario::from_toml("[task.VS]\ngain = 1.0\n").unwrap();
    let e = twice.validate().unwrap_err().to_string();
    assert!(e.contains("vs_gain"), "{e}");
}

#[test]
fn a_run_with_com_writes_its_table_into_config_toml_and_repeats_from_it() {
    let dir = common::tempdir();
    let config = dir.path().join("com.toml");
    std::fs::write(
        &config,
        "stack = \"COM << JOINTS\"\nduration = 0.5\n[task.COM]\ngain = 1.5\ntarget = [0.0, 0.0, 0.6]\n",
    )
    .unwrap();
    let out = dir.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--config",
        config.to_str().unwrap(),
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let written = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let again = Scenario::from_toml(&written).expect("config.toml reads back");
    assert_eq!(again.task["COM"]["gain"].as_float(), Some(1.5), "{written}");
    assert_eq!(again.stack, "COM << JOINTS");
}
