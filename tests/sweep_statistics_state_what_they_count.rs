//! A sweep's statistics state what they count: every mean says its n and how many runs had no
//! value (a time to converge averaged over the seeds that converged says so), and the axes
//! pooled into a mean are named, in the figure and on the page, as are the runs it is taken
//! from and the model they simulate.

mod common;

use std::path::Path;

/// A grid of 2 × 2 × 2 points, 0.2 s each; then two runs' summaries say they converged (the
/// others did not: their `converged_at_s` is null).
fn sweep_with_some_converged(dir: &Path) -> std::path::PathBuf {
    let spec = dir.join("grid.toml");
    std::fs::write(
        &spec,
        "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.2\nimages = false\n\
         [axes]\nyaw_target = [0.6, 0.8]\ncamera_noise_sigma = [0.0, 2.0]\ncamera_blur = [0.0, 0.5]\n",
    )
    .unwrap();
    let out = dir.join("s");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let mut converged = 0;
    for run in std::fs::read_dir(out.join("runs")).unwrap() {
        let run = run.unwrap().path();
        let name = run.file_name().unwrap().to_string_lossy().to_string();
        // Both blurs of yaw 0.6 and noise 0 "converged".
        if name.contains("camera_noise_sigma=0.0-yaw_target=0.6") {
            let path = run.join("summary.json");
            let mut s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            s["converged_at_s"] = serde_json::json!(0.1);
            std::fs::write(&path, serde_json::to_string_pretty(&s).unwrap()).unwrap();
            converged += 1;
        }
    }
    assert_eq!(converged, 2, "two runs edited");
    let o = common::floatsim(&["sweep", "merge", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    out
}

fn titles(out: &Path) -> Vec<String> {
    let figures: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("figures.json")).unwrap()).unwrap();
    figures
        .iter()
        .map(|f| f["title"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn means_state_their_n_what_they_left_out_and_the_pooled_axes() {
    let tmp = common::tempdir();
    let out = sweep_with_some_converged(tmp.path());
    let html = std::fs::read_to_string(out.join("sweep.html")).unwrap();
    let titles = titles(&out);
    // The time to converge against yaw, a line per blur: a mean over the 1 run of 2 (the noise
    // levels, pooled) that converged at yaw 0.6, and over none at 0.8: the caption says so, in
    // the figure and on the page.
    let expected = "converged (< 2 px) at [s] against yaw_target: mean ± standard deviation \
                    across runs (n = 0–1 per point), pooled over camera_noise_sigma; \
                    not converged in 6 of 8 runs (left out); from all 8 runs, model: the \
                    built-in COMAN";
    assert!(titles.iter().any(|t| t == expected), "{titles:#?}");
    assert!(
        html.contains(&expected.replace('<', "&lt;")),
        "the page's caption: {html}"
    );
    // A figure every run has: n = 2 per point, nothing left out.
    let complete = "final visual error [px] against camera_noise_sigma: mean ± standard \
                    deviation across runs (n = 2 per point), pooled over yaw_target; from all 8 \
                    runs, model: the built-in COMAN";
    assert!(titles.iter().any(|t| t == complete), "{titles:#?}");
    // The axis plotted against is never said to be pooled.
    assert!(
        !titles
            .iter()
            .any(|t| t.contains("against yaw_target") && t.contains("pooled over yaw_target")),
        "{titles:#?}"
    );
}
