//! A logged run replays: restoring the physics state of a row of `timeseries.csv` (qpos, qvel,
//! the solver's warm start, the time) and stepping under the next rows' servo references
//! reproduces the next rows to 1e-9 — with self-contacts that push, and with the feet held by
//! equality constraints, where the warm start matters. `render --run` shows any logged instant.

mod common;

use floatsim::runs::replay::LoggedRun;

/// Runs `stack` for `duration` s logging every control tick, and checks the replay from a few rows.
fn replays(stack: &str, duration: &str) {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--stack",
        stack,
        "--duration",
        duration,
        "--log-rate",
        "1000",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let run = LoggedRun::open(&out).unwrap();
    let setup = run.setup().unwrap();
    let states: Vec<_> = run.states().unwrap().map(|s| s.unwrap()).collect();
    assert!(states.len() > 400, "{} rows", states.len());
    let mut worst = 0.0f64;
    for start in [0, states.len() / 3, states.len() - 60] {
        let mut data = setup.physics.clone();
        states[start].restore(&mut data);
        for next in &states[start + 1..start + 50] {
            next.servo(&mut data, &setup.robot.hinges);
            data.step();
            let gap = data
                .qpos()
                .iter()
                .zip(&next.qpos)
                .chain(data.qvel().iter().zip(&next.qvel))
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                gap <= 1e-9,
                "{stack}: replay from t = {} differs by {gap:e} at t = {}",
                states[start].time,
                next.time
            );
            worst = worst.max(gap);
        }
    }
    eprintln!("{stack}: largest replay difference {worst:e}");
}

#[test]
fn a_run_with_pushing_self_contacts_replays_from_any_logged_row() {
    replays("VS << (CMC + JOINTS + SCA)", "1.5");
}

#[test]
fn a_run_with_the_feet_held_replays_from_any_logged_row() {
    replays("VS << (CONT + JOINTS)", "1.0");
}

#[test]
fn a_logged_instant_renders_as_the_run_saw_it() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&["run", "--duration", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    // The last camera frame of the run and a re-render of its last logged instant are the same
    // image (same state, same renderer, same camera).
    let png = tmp.path().join("end.png");
    let o = common::floatsim(&[
        "render",
        "--run",
        out.to_str().unwrap(),
        "--time",
        "1",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let again = image::open(&png).unwrap().to_rgb8();
    let seen = image::open(out.join("camera_end_raw.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(again.dimensions(), seen.dimensions());
    assert!(
        again == seen,
        "the re-rendered frame differs from the run's"
    );
    // From an orbit around the robot, and an instant that was not logged.
    let o = common::floatsim(&[
        "render",
        "--run",
        out.to_str().unwrap(),
        "--time",
        "0.55",
        "--orbit",
        "120",
        "-10",
        "3",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: no row of '{}' at t = 0.55 s; the nearest are at 0.5 s and 0.6 s\n",
            out.join("timeseries.csv").display()
        )
    );
    let o = common::floatsim(&[
        "render",
        "--run",
        out.to_str().unwrap(),
        "--time",
        "0.5",
        "--orbit",
        "120",
        "-10",
        "3",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
}
