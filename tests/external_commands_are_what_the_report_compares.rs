//! A user's controller in the loop: what it commands, integrated on the controller's model, is
//! the "commanded" of the time series (velocity and position commands alike), and the camera
//! frames reach it once each when it asks for them, disturbed as the features are.

mod common;

/// A Python client: `velocity` sends 0.1 rad/s on WaistYaw, `position` sends the initial
/// posture with WaistYaw 0.1 rad further; `images` asks for frames, checks and counts them into
/// the file argv[2] (and the first frame's bytes into argv[2].first).
const CLIENT: &str = r#"
import json, sys
mode = sys.argv[1]
stdin = sys.stdin.buffer
hello = json.loads(stdin.readline())
w = hello["joints"].index("WaistYaw")
q0 = hello["q"]
print(json.dumps({"images": mode == "images"}), flush=True)
frames = 0
for line in stdin:
    tick = json.loads(line)
    if tick["type"] == "end":
        break
    if "image_bytes" in tick:
        image = stdin.read(tick["image_bytes"])
        assert len(image) == hello["image_width"] * hello["image_height"] * 3, len(image)
        assert len(set(image[::997])) > 10, "a uniform image"
        if frames == 0:
            open(sys.argv[2] + ".first", "wb").write(image)
        frames += 1
    elif mode == "images":
        assert tick["tick"] > 0, "no frame with the first tick"
    if mode == "position":
        q = list(q0)
        q[w] += 0.1
        print(json.dumps({"q": q}), flush=True)
    else:
        qdot = [0.0] * len(q0)
        qdot[w] = 0.1 if mode == "velocity" else 0.0
        print(json.dumps({"qdot": qdot}), flush=True)
if mode == "images":
    open(sys.argv[2], "w").write(str(frames))
"#;

fn run(mode: &str, tmp: &std::path::Path, duration: &str) -> std::path::PathBuf {
    run_with(mode, tmp, duration, &[])
}

/// [`run`] with more options for `floatsim run`.
fn run_with(
    mode: &str,
    tmp: &std::path::Path,
    duration: &str,
    more: &[&str],
) -> std::path::PathBuf {
    let client = tmp.join("client.py");
    std::fs::write(&client, CLIENT).unwrap();
    let dir = tmp.join(mode);
    let command = format!(
        "python3 '{}' {mode} '{}'",
        client.display(),
        tmp.join("frames").display()
    );
    let mut args = vec![
        "run",
        "--duration",
        duration,
        "--no-images",
        "--log-rate",
        "100",
        "--controller-exec",
        &command,
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    let o = common::floatsim(&args);
    assert_eq!(common::exit_code(&o), 0, "{mode}: {}", common::stderr(&o));
    dir
}

/// The time and the commanded WaistYaw of every row.
fn commanded_waist_yaw(dir: &std::path::Path) -> Vec<(f64, f64)> {
    let (header, rows) = common::timeseries(dir);
    let col = header
        .iter()
        .position(|h| h == "commanded_WaistYaw_rad")
        .unwrap();
    rows.iter()
        .map(|r| (r[0].parse().unwrap(), r[col].parse().unwrap()))
        .collect()
}

#[test]
fn a_velocity_command_is_integrated_into_the_commanded_joints() {
    let tmp = common::tempdir();
    let rows = commanded_waist_yaw(&run("velocity", tmp.path(), "0.3"));
    let q0 = rows[0].1;
    assert!(rows.len() > 20);
    for (t, q) in &rows {
        assert!(
            (q - (q0 + 0.1 * t)).abs() < 1e-9,
            "t = {t}: {q} vs {}",
            q0 + 0.1 * t
        );
    }
}

#[test]
fn a_position_command_is_the_commanded_joint_position() {
    let tmp = common::tempdir();
    let rows = commanded_waist_yaw(&run("position", tmp.path(), "0.3"));
    let q0 = rows[0].1;
    for (t, q) in &rows[1..] {
        assert!((q - (q0 + 0.1)).abs() < 1e-12, "t = {t}: {q}");
    }
    // ... and MuJoCo's servo follows it: the measured joint ends near it.
    let (header, last) = {
        let (h, r) = common::timeseries(&tmp.path().join("position"));
        (h, r.last().unwrap().clone())
    };
    let col = header
        .iter()
        .position(|h| h == "measured_WaistYaw_rad")
        .unwrap();
    let measured: f64 = last[col].parse().unwrap();
    assert!(
        (measured - (q0 + 0.1)).abs() < 0.02,
        "{measured} vs {}",
        q0 + 0.1
    );
}

#[test]
fn frames_reach_a_client_that_asks_once_each() {
    let tmp = common::tempdir();
    run("images", tmp.path(), "0.25");
    // Frames at t = 0, 0.1 and 0.2 s (10 Hz).
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("frames")).unwrap(),
        "3"
    );
}

#[test]
fn disturbed_frames_reach_a_client_that_asks_disturbed() {
    let (clean, noisy) = (common::tempdir(), common::tempdir());
    run("images", clean.path(), "0.25");
    run_with(
        "images",
        noisy.path(),
        "0.25",
        &["--camera-noise-sigma", "10", "--seed", "3"],
    );
    // Every frame reaches it under the disturbances too, once each ...
    assert_eq!(
        std::fs::read_to_string(noisy.path().join("frames")).unwrap(),
        "3"
    );
    // ... and it is the noisy frame: the rendered one with N(0, 10²) per channel, clamped to
    // 0..255 (mean |offset| 10·√(2/π) ≈ 8 where nothing clamps).
    let first = |d: &tempfile::TempDir| std::fs::read(d.path().join("frames.first")).unwrap();
    let (a, b) = (first(&clean), first(&noisy));
    assert_eq!(a.len(), b.len());
    let mean_abs = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
        .sum::<f64>()
        / a.len() as f64;
    assert!(
        (5.0..9.0).contains(&mean_abs),
        "mean |noisy − clean| = {mean_abs}"
    );
}
