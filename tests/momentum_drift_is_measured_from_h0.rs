//! With an initial twist the momentum is not zero but h₀: the figures that say whether it is
//! conserved are ‖h − h₀‖ (MuJoCo's, against its own value at t = 0) and ‖A q̇* − h₀‖ (the
//! command's CMC residual), in the summary and in every row. h₀ for CMC comes from the
//! controller's own A(q₀) applied to the measured state: with a mass-scaled controller, MuJoCo's
//! h₀ would make CMC command a base velocity the robot does not have, and the commanded base
//! would part from the measured one at once.

mod common;

use std::path::Path;

use serde_json::Value;

fn run(dir: &Path, name: &str, extra: &[&str]) -> (Value, std::path::PathBuf) {
    let out = dir.join(name);
    let mut args = vec![
        "run",
        "--stack",
        "P << (CMC + JOINTS)",
        "--duration",
        "2",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = common::floatsim(&args);
    assert!(o.status.success(), "{}", common::stderr(&o));
    (common::summary(&out), out)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn config(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn the_drift_from_h0_with_a_twist_is_at_the_level_of_a_start_from_rest() {
    let tmp = common::tempdir();
    let (rest, _) = run(tmp.path(), "rest", &[]);
    let twist = config(
        tmp.path(),
        "twist.toml",
        "initial_base_twist = [0.05, 0.0, 0.02, 0.0, 0.0, 0.1]\n",
    );
    let (moving, out) = run(tmp.path(), "twist", &["--config", &twist]);
    // From rest h₀ = 0: the drift is the momentum itself.
    for (drift, norm) in [
        ("max_linear_momentum_drift", "max_linear_momentum"),
        ("max_angular_momentum_drift", "max_angular_momentum"),
    ] {
        assert_eq!(rest[drift], rest[norm], "{drift}");
    }
    let h0 = &moving["initial_momentum"]["measured"];
    let h0_lin = (0..3).map(|i| f(&h0[i]).powi(2)).sum::<f64>().sqrt();
    assert!(h0_lin > 1.0, "a 32 kg robot at 5 cm/s: {h0}");
    // The norms say |h₀|, which is not a conservation error...
    assert!(f(&moving["max_linear_momentum"]) > 0.9 * h0_lin);
    assert!(f(&moving["max_commanded_momentum"]) > 0.9 * h0_lin);
    // ...the drifts are, and they are at the level of a start from rest.
    for key in ["max_linear_momentum_drift", "max_angular_momentum_drift"] {
        let (d, d_rest) = (f(&moving[key]), f(&rest[key]));
        assert!(
            d < 10.0 * d_rest.max(1e-6),
            "{key}: {d} with a twist, {d_rest} from rest"
        );
    }
    assert!(f(&moving["max_commanded_momentum_residual"]) < 1e-9);
    // The same in every row of the time series.
    let mut csv = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header = csv.headers().unwrap().clone();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (lin, residual) = (
        col("measured_linear_momentum_drift_kgm_s"),
        col("commanded_momentum_residual"),
    );
    col("measured_angular_momentum_drift_kgm2_s");
    let mut rows = 0;
    for r in csv.records() {
        let r = r.unwrap();
        assert!(r[lin].parse::<f64>().unwrap() <= f(&moving["max_linear_momentum_drift"]));
        assert!(r[residual].parse::<f64>().unwrap() < 1e-9);
        rows += 1;
    }
    assert_eq!(rows, 21);
}

#[test]
fn h0_comes_from_the_controllers_own_model_so_a_mass_error_does_not_part_the_base_at_once() {
    let tmp = common::tempdir();
    // A straight drift: every body moves at 5 cm/s, so the base's velocity is the CoM's.
    let cfg = config(
        tmp.path(),
        "scaled.toml",
        "initial_base_twist = [0.05, 0.0, 0.0, 0.0, 0.0, 0.0]\n[controller_mass_scale]\nlegs = 1.3\n",
    );
    let (s, out) = run(tmp.path(), "scaled", &["--config", &cfg]);
    let (measured, controller) = (
        &s["initial_momentum"]["measured"],
        &s["initial_momentum"]["controller"],
    );
    // Same velocity, heavier legs in the controller's model: its h₀ is larger by the legs' extra mass.
    let (m_lin, c_lin) = (f(&measured[0]), f(&controller[0]));
    assert!(
        c_lin > 1.05 * m_lin && c_lin < 1.3 * m_lin,
        "{m_lin} {c_lin}"
    );
    assert!(f(&s["max_commanded_momentum_residual"]) < 1e-9);
    // With that h₀ the commanded base moves as the measured one does: the posture holds, so
    // the command is the measured twist. (MuJoCo's h₀ through the heavier model would command
    // m/m' of the speed: the base would part by about 1 cm in 2 s.)
    let mut csv = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header = csv.headers().unwrap().clone();
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    let x = |r: &csv::StringRecord, c: &str| -> f64 { r[col(c)].parse().unwrap() };
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    let commanded = x(last, "commanded_base_x_m") - x(first, "commanded_base_x_m");
    let measured_x = x(last, "measured_base_x_m") - x(first, "measured_base_x_m");
    assert!(measured_x > 0.09, "the base drifted 10 cm: {measured_x}");
    assert!(
        (commanded - measured_x).abs() < 1e-3,
        "commanded {commanded} m, measured {measured_x} m"
    );
}
