//! Benchmarks of green-dot extraction on a synthetic 640×480 frame: full-frame search and tracked windows.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use floatsim::vision::disturbance::CameraDisturbance;
use floatsim::vision::features::{extract_full_frame, FeatureExtractor, FeatureSettings};
use image::{Rgb, RgbImage};

/// A shaded grey wall with four anti-aliased green discs (radius 7 px), shifted by `(du, dv)` [px].
fn frame(du: f64, dv: f64) -> RgbImage {
    let centres = [
        (230.3, 150.6),
        (410.8, 160.2),
        (405.1, 330.7),
        (236.4, 318.9),
    ];
    RgbImage::from_fn(640, 480, |x, y| {
        let light = 1.0 - 0.25 * f64::from(x) / 640.0 - 0.15 * f64::from(y) / 480.0;
        let mut cover: f64 = 0.0;
        for (u, v) in centres {
            let (cu, cv) = (u + du, v + dv);
            if (f64::from(x) - cu).abs() > 9.0 || (f64::from(y) - cv).abs() > 9.0 {
                continue;
            }
            let mut inside = 0;
            for s in 0..64 {
                let pu = f64::from(x) - 0.5 + (f64::from(s % 8) + 0.5) / 8.0;
                let pv = f64::from(y) - 0.5 + (f64::from(s / 8) + 0.5) / 8.0;
                if (pu - cu).powi(2) + (pv - cv).powi(2) <= 49.0 {
                    inside += 1;
                }
            }
            cover += f64::from(inside) / 64.0;
        }
        let a = cover.min(1.0);
        let mix = |green: f64| ((a * green + (1.0 - a) * 0.8) * light * 255.0).round() as u8;
        Rgb([mix(0.1), mix(0.8), mix(0.1)])
    })
}

fn extraction(c: &mut Criterion) {
    let settings = FeatureSettings::default();
    let frames = [frame(0.0, 0.0), frame(1.7, -0.9)];
    let noisy_frame = noisy(frame(0.0, 0.0));
    for image in frames.iter().chain([&noisy_frame]) {
        extract_full_frame(image, &settings).expect("the benchmark frames show four dots");
    }

    c.bench_function("extract_full_frame_640x480", |b| {
        b.iter(|| extract_full_frame(black_box(&frames[0]), &settings))
    });

    c.bench_function("extract_full_frame_640x480_salt_and_pepper", |b| {
        b.iter(|| extract_full_frame(black_box(&noisy_frame), &settings))
    });

    let mut extractor =
        FeatureExtractor::new(settings.clone()).expect("default settings are valid");
    let mut next = 0;
    c.bench_function("extract_tracked_640x480", |b| {
        b.iter(|| {
            // Alternate two frames so that the blobs move between calls, as they do in the servo loop.
            next = 1 - next;
            extractor.extract(black_box(&frames[next]))
        })
    });

    // The run's disturbances (σ 10, 1 % salt and pepper, blur 1 px), computed where read.
    let disturbance = CameraDisturbance {
        seed: 1,
        noise_sigma: 10.0,
        salt_pepper: 0.01,
        blur: 1.0,
        ..Default::default()
    };
    let mut disturbed = disturbance.frame();
    let mut index = 0;
    c.bench_function("extract_tracked_640x480_disturbed", |b| {
        b.iter(|| {
            next = 1 - next;
            index += 1;
            disturbed.load(frames[next].clone(), index);
            extractor.extract_from(black_box(&mut disturbed))
        })
    });
    c.bench_function("disturb_whole_640x480", |b| {
        b.iter(|| {
            index += 1;
            disturbed.load(frames[0].clone(), index);
            disturbed.full().as_raw()[0]
        })
    });
}

/// `frame` with 5% of the pixels set to white, black or pure green (a fixed xorshift sequence).
fn noisy(mut image: RgbImage) -> RgbImage {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    for p in image.pixels_mut() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        if state % 100 < 5 {
            *p = [Rgb([255, 255, 255]), Rgb([0, 0, 0]), Rgb([0, 255, 0])]
                [(state / 100 % 3) as usize];
        }
    }
    image
}

criterion_group!(benches, extraction);
criterion_main!(benches);
