//! A disturbed run's noise on the feature scan's grid is drawn ahead on a spare core, or by the
//! run's thread when no core is spare: the run's time series and summary are the same bytes
//! either way.

use std::sync::atomic::AtomicBool;

use floatsim::config::scenario::Scenario;
use floatsim::cores::{self, Claim};
use floatsim::report::run_dir::RunDir;
use floatsim::runs::experiment::run_experiment;
use floatsim::vision::noise_ahead::frames_drawn_ahead;

mod common;

/// Runs a 2 s disturbed run into `out` (with the report's images, whose animation makes every
/// second frame whole, if `images`); returns how many frames took noise drawn ahead.
fn run(out: &std::path::Path, images: bool) -> u64 {
    let scenario = Scenario {
        duration: 2.0,
        images,
        camera_noise_sigma: 10.0,
        camera_salt_pepper: 0.01,
        camera_blur: 1.0,
        ..Scenario::default()
    };
    let dir = RunDir::create(out).expect("a new run directory");
    let before = frames_drawn_ahead();
    run_experiment(scenario, &dir, &AtomicBool::new(false), |_| {}).expect("the run");
    frames_drawn_ahead() - before
}

#[test]
fn a_disturbed_run_is_the_same_bytes_with_its_noise_drawn_ahead_or_as_read() {
    if cores::available() < 2 {
        eprintln!("one core: no core is ever spare, so noise is never drawn ahead");
        return;
    }
    let dir = common::tempdir();
    for images in [false, true] {
        let ahead = dir.path().join(format!("ahead-{images}"));
        let inline = dir.path().join(format!("inline-{images}"));
        let drawn_ahead = run(&ahead, images);
        // Every core claimed, as by other runs: the run draws its noise itself.
        let claims: Vec<Claim> = (0..cores::available()).map(|_| Claim::new()).collect();
        let drawn_inline = run(&inline, images);
        drop(claims);
        // 20 frames at 10 Hz: all but the first (and any the thread had not begun) drawn ahead.
        assert!(
            drawn_ahead >= 15,
            "images {images}: {drawn_ahead} frames drawn ahead"
        );
        assert_eq!(drawn_inline, 0, "no core was spare");
        let mut files = vec!["timeseries.csv", "summary.json", "figures.json"];
        if images {
            files.extend(["camera_start.png", "camera_end.png", "camera.gif"]);
        }
        for f in files {
            let (a, b) = (
                std::fs::read(ahead.join(f)).expect(f),
                std::fs::read(inline.join(f)).expect(f),
            );
            assert!(
                a == b,
                "images {images}: {f} differs drawn ahead and as read"
            );
        }
    }
}
