//! Tests of the feature pipeline: accuracy on rendered dots, filters, tracking, and crops that match the full frame.

use super::crop::Rect;
use super::pipeline::SearchPath;
use super::*;
use image::{ImageBuffer, Rgb};
use imageproc::filter::gaussian_blur_f32;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

const W: u32 = 640;
const H: u32 = 480;

/// A green dot of the synthetic wall.
#[derive(Debug, Clone, Copy)]
struct Dot {
    centre: PixelPoint,
    radius: f64,
}

fn dot(u: f64, v: f64, radius: f64) -> Dot {
    Dot {
        centre: PixelPoint::new(u, v),
        radius,
    }
}

/// Cabin lighting: 1 at the top-left corner down to 0.6 at the bottom-right.
fn light(x: u32, y: u32) -> f64 {
    1.0 - 0.25 * f64::from(x) / f64::from(W) - 0.15 * f64::from(y) / f64::from(H)
}

fn quantise(value: f64) -> u8 {
    (value * 255.0).round().clamp(0.0, 255.0) as u8
}

/// A light grey wall with anti-aliased green discs (16 × 16 supersampling), both under the same light.
fn render(dots: &[Dot]) -> RgbImage {
    let mut cover = vec![0.0_f64; (W * H) as usize];
    for d in dots {
        let (c, r) = (d.centre, d.radius);
        let lo = |x: f64| (x - r - 1.0).floor().max(0.0) as u32;
        let hi = |x: f64, size: u32| ((x + r + 1.0).ceil().max(0.0) as u32).min(size - 1);
        for y in lo(c.v)..=hi(c.v, H) {
            for x in lo(c.u)..=hi(c.u, W) {
                let mut inside = 0;
                for sy in 0..16 {
                    for sx in 0..16 {
                        let pu = f64::from(x) - 0.5 + (f64::from(sx) + 0.5) / 16.0;
                        let pv = f64::from(y) - 0.5 + (f64::from(sy) + 0.5) / 16.0;
                        if (pu - c.u).powi(2) + (pv - c.v).powi(2) <= r * r {
                            inside += 1;
                        }
                    }
                }
                let a = &mut cover[(y * W + x) as usize];
                *a = (*a + f64::from(inside) / 256.0).min(1.0);
            }
        }
    }
    ImageBuffer::from_fn(W, H, |x, y| {
        let (l, a) = (light(x, y), cover[(y * W + x) as usize]);
        let grey = 0.8 * l;
        let mix = |green: f64| quantise(a * green * l + (1.0 - a) * grey);
        Rgb([mix(0.1), mix(0.8), mix(0.1)])
    })
}

/// Four dots near the corners of a random rectangle, listed top-left, top-right, bottom-right, bottom-left.
fn pattern(rng: &mut ChaCha8Rng) -> [Dot; 4] {
    let cu = 320.0 + rng.gen_range(-60.0..60.0);
    let cv = 240.0 + rng.gen_range(-40.0..40.0);
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(su, sv)| {
        dot(
            cu + su * rng.gen_range(70.0..110.0),
            cv + sv * rng.gen_range(50.0..90.0),
            rng.gen_range(6.0..8.0),
        )
    })
}

/// `dots` rotated by `angle` [rad] about their mean (clockwise on screen) and then shifted by `(du, dv)`.
fn moved(dots: &[Dot; 4], angle: f64, du: f64, dv: f64) -> [Dot; 4] {
    let mean = dots
        .iter()
        .map(|d| d.centre)
        .fold((0.0, 0.0), |s, c| (s.0 + c.u / 4.0, s.1 + c.v / 4.0));
    let (sin, cos) = angle.sin_cos();
    dots.map(|d| {
        let (x, y) = (d.centre.u - mean.0, d.centre.v - mean.1);
        dot(
            mean.0 + cos * x - sin * y + du,
            mean.1 + sin * x + cos * y + dv,
            d.radius,
        )
    })
}

/// Sets `fraction` of the pixels to white, black or pure green, one third each.
fn salt_and_pepper(image: &mut RgbImage, fraction: f64, rng: &mut ChaCha8Rng) {
    for p in image.pixels_mut() {
        if rng.gen_bool(fraction) {
            *p = match rng.gen_range(0..3) {
                0 => Rgb([255, 255, 255]),
                1 => Rgb([0, 0, 0]),
                _ => Rgb([0, 255, 0]),
            };
        }
    }
}

fn brightness(image: &RgbImage, factor: f64) -> RgbImage {
    let mut out = image.clone();
    for c in out.iter_mut() {
        *c = (f64::from(*c) * factor).round().min(255.0) as u8;
    }
    out
}

/// The exact pipeline on one full-frame crop: the ground truth for every faster path.
fn reference(image: &RgbImage, settings: &FeatureSettings) -> Vec<Detection> {
    let pipeline = Pipeline::new(settings.clone()).expect("valid test settings");
    let (w, h) = image.dimensions();
    if w == 0 || h == 0 {
        return Vec::new();
    }
    pipeline.detect(image, vec![Rect::full(w, h)])
}

fn max_error(blobs: &[Blob; 4], dots: &[Dot; 4]) -> f64 {
    blobs
        .iter()
        .zip(dots)
        .map(|(b, d)| b.centre.distance(d.centre))
        .fold(0.0, f64::max)
}

fn truth(dots: &[Dot; 4]) -> [PixelPoint; 4] {
    dots.map(|d| d.centre)
}

#[test]
fn finds_centres_within_a_fifth_of_a_pixel_on_clean_frames() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..20 {
        let dots = pattern(&mut rng);
        let blobs =
            extract_full_frame(&render(&dots), &FeatureSettings::default()).expect("four dots");
        let blobs = match_to(blobs, &truth(&dots));
        assert!(max_error(&blobs, &dots) < 0.2, "{blobs:?} vs {dots:?}");
        for (b, d) in blobs.iter().zip(&dots) {
            let area = PI * d.radius * d.radius;
            assert!(
                (b.area_px - area).abs() < 0.05 * area,
                "{} vs {area}",
                b.area_px
            );
        }
    }
}

#[test]
fn finds_centres_within_half_a_pixel_under_noise_blur_and_brightness() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let settings = FeatureSettings::default();
    for case in 0..6 {
        for _ in 0..5 {
            let dots = pattern(&mut rng);
            let mut image = render(&dots);
            match case {
                0 => salt_and_pepper(&mut image, 0.05, &mut rng),
                1 => image = gaussian_blur_f32(&image, 1.0),
                2 => image = brightness(&image, 0.6),
                3 => image = brightness(&image, 1.3),
                4 => {
                    salt_and_pepper(&mut image, 0.05, &mut rng);
                    image = brightness(&gaussian_blur_f32(&image, 1.0), 0.6);
                }
                _ => {
                    image = brightness(&gaussian_blur_f32(&image, 1.0), 1.3);
                    salt_and_pepper(&mut image, 0.05, &mut rng);
                }
            }
            let blobs = extract_full_frame(&image, &settings)
                .unwrap_or_else(|e| panic!("case {case}: {e}"));
            let error = max_error(&match_to(blobs, &truth(&dots)), &dots);
            assert!(error < 0.5, "case {case}: error {error}");
        }
    }
}

#[test]
fn a_fifth_blob_reports_five() {
    let dots = pattern(&mut ChaCha8Rng::seed_from_u64(3));
    let mut all = dots.to_vec();
    all.push(dot(330.0, 245.0, 7.0));
    let error = extract_full_frame(&render(&all), &FeatureSettings::default());
    assert_eq!(error, Err(VisionError::FeaturesLost { found: 5, cut: 0 }));
    assert_eq!(
        error.unwrap_err().to_string(),
        "features lost: expected 4 green dots, found 5"
    );
}

#[test]
fn a_missing_dot_reports_three() {
    let dots = pattern(&mut ChaCha8Rng::seed_from_u64(4));
    let error = extract_full_frame(&render(&dots[..3]), &FeatureSettings::default());
    assert_eq!(error, Err(VisionError::FeaturesLost { found: 3, cut: 0 }));
}

#[test]
fn a_grey_wall_reports_zero() {
    let error = extract_full_frame(&render(&[]), &FeatureSettings::default());
    assert_eq!(error, Err(VisionError::FeaturesLost { found: 0, cut: 0 }));
}

#[test]
fn a_dot_cut_by_the_image_border_is_rejected() {
    let mut dots = pattern(&mut ChaCha8Rng::seed_from_u64(5)).to_vec();
    dots[0] = dot(0.3, 200.0, 7.0);
    let settings = FeatureSettings::default();
    let image = render(&dots);
    assert_eq!(
        extract_full_frame(&image, &settings),
        Err(VisionError::FeaturesLost { found: 3, cut: 0 })
    );
    assert_eq!(
        Pipeline::new(settings.clone())
            .expect("valid")
            .run(&image, &[])
            .0,
        reference(&image, &settings)
    );
}

#[test]
fn the_robot_body_is_not_green() {
    let dots = pattern(&mut ChaCha8Rng::seed_from_u64(6));
    let mut image = render(&dots);
    let body = [
        (Rgb([230, 120, 20]), 20..120, 300..470),
        (Rgb([250, 250, 250]), 150..260, 380..480),
        (Rgb([120, 125, 120]), 500..640, 0..200),
        (Rgb([35, 38, 35]), 560..640, 300..360),
    ];
    for (colour, xs, ys) in body {
        for y in ys {
            for x in xs.clone() {
                image.put_pixel(x, y, colour);
            }
        }
    }
    let blobs = extract_full_frame(&image, &FeatureSettings::default()).expect("four dots");
    assert!(max_error(&match_to(blobs, &truth(&dots)), &dots) < 0.2);
}

#[test]
fn first_detection_is_ordered_clockwise_from_the_top_left_even_rotated_by_30_degrees() {
    let square = [
        dot(240.0, 160.0, 7.0),
        dot(400.0, 160.0, 7.0),
        dot(400.0, 320.0, 7.0),
        dot(240.0, 320.0, 7.0),
    ];
    for degrees in [0.0_f64, 30.0, -30.0] {
        let dots = moved(&square, degrees.to_radians(), 0.3, -0.2);
        let blobs =
            extract_full_frame(&render(&dots), &FeatureSettings::default()).expect("four dots");
        assert!(max_error(&blobs, &dots) < 0.2, "{degrees}°: {blobs:?}");
    }
}

#[test]
fn tracking_keeps_identity_through_a_rotation_past_45_degrees() {
    let square = [
        dot(240.0, 160.0, 7.0),
        dot(400.0, 160.0, 7.0),
        dot(400.0, 320.0, 7.0),
        dot(240.0, 320.0, 7.0),
    ];
    let mut extractor = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
    for step in 0..=18 {
        let dots = moved(&square, f64::from(step * 5).to_radians(), 0.0, 0.0);
        let blobs = extractor.extract(&render(&dots)).expect("four dots");
        assert!(max_error(&blobs, &dots) < 0.2, "{} degrees", step * 5);
    }
    // Without history the same 90° frame is ordered by angle again, i.e. relabelled.
    extractor.reset();
    let dots = moved(&square, 90.0_f64.to_radians(), 0.0, 0.0);
    let blobs = extractor.extract(&render(&dots)).expect("four dots");
    assert!(blobs[0].centre.distance(dots[3].centre) < 0.2);
}

#[test]
fn tracking_keeps_identity_when_neighbours_pass_each_others_angle() {
    let before = [
        dot(300.0, 140.0, 7.0),
        dot(345.0, 180.0, 7.0),
        dot(420.0, 330.0, 7.0),
        dot(215.0, 320.0, 7.0),
    ];
    let mut after = before;
    after[0].centre.u = 335.0;
    after[1].centre.u = 315.0;
    let settings = FeatureSettings::default();
    let by_angle = extract_full_frame(&render(&after), &settings).expect("four dots");
    assert!(
        by_angle[0].centre.distance(after[1].centre) < 0.2,
        "the scenario must swap the angular order"
    );

    let mut extractor = FeatureExtractor::new(settings).expect("valid");
    let first = extractor.extract(&render(&before)).expect("four dots");
    assert!(max_error(&first, &before) < 0.2);
    let second = extractor.extract(&render(&after)).expect("four dots");
    assert!(max_error(&second, &after) < 0.2, "{second:?}");
}

#[test]
fn reset_to_matches_the_first_detection_to_the_desired_features() {
    let dots = pattern(&mut ChaCha8Rng::seed_from_u64(8));
    let desired = [dots[2], dots[0], dots[3], dots[1]].map(|d| d.centre);
    let mut extractor = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
    extractor.reset_to(desired);
    let blobs = extractor.extract(&render(&dots)).expect("four dots");
    for (b, d) in blobs.iter().zip(&desired) {
        assert!(b.centre.distance(*d) < 0.2);
    }
}

#[test]
fn match_to_ignores_translation_and_scale_of_the_pattern() {
    let reference = [
        PixelPoint::new(0.0, 0.0),
        PixelPoint::new(10.0, 0.0),
        PixelPoint::new(10.0, 10.0),
        PixelPoint::new(0.0, 10.0),
    ];
    // Shifted by far more than the dot spacing, scaled and shuffled.
    let blobs = [3, 1, 0, 2].map(|i: usize| Blob {
        centre: PixelPoint::new(500.0 + 1.5 * reference[i].u, -300.0 + 1.5 * reference[i].v),
        area_px: i as f64,
    });
    let matched = match_to(blobs, &reference);
    assert_eq!(matched.map(|b| b.area_px), [0.0, 1.0, 2.0, 3.0]);
}

#[test]
fn tracked_windows_give_the_full_frame_result_on_a_moving_sequence() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let settings = FeatureSettings::default();
    let base = pattern(&mut rng);
    let mut extractor = FeatureExtractor::new(settings.clone()).expect("valid");
    let mut frame = |angle: f64, du: f64, dv: f64, extractor: &mut FeatureExtractor| {
        let dots = moved(&base, angle, du, dv);
        let mut image = render(&dots);
        // A little green noise everywhere; the opening must remove it in windows and full frame alike.
        for _ in 0..200 {
            let (x, y) = (rng.gen_range(0..W), rng.gen_range(0..H));
            image.put_pixel(x, y, Rgb([0, 255, 0]));
        }
        let blobs = extractor.extract(&image).expect("four dots");
        let mut want: Vec<Blob> = reference(&image, &settings)
            .iter()
            .map(|d| d.blob)
            .collect();
        for b in &blobs {
            let at = want
                .iter()
                .position(|w| w == b)
                .expect("same blob, bit for bit");
            want.swap_remove(at);
        }
        assert!(max_error(&blobs, &dots) < 0.3, "{blobs:?} vs {dots:?}");
    };
    for t in 0..30 {
        let t = f64::from(t);
        frame(0.012 * t, 2.3 * t, -1.1 * t + 0.37, &mut extractor);
        if t > 0.0 {
            assert_eq!(extractor.last_path, SearchPath::Tracked);
        }
    }
    frame(0.35, 69.0 + 150.0, -32.0 + 90.0, &mut extractor);
    assert_eq!(extractor.last_path, SearchPath::FullFrame);
    frame(0.36, 69.0 + 150.5, -32.0 + 90.0, &mut extractor);
    assert_eq!(extractor.last_path, SearchPath::Tracked);
}

#[test]
fn a_lost_frame_keeps_the_identity() {
    let square = [
        dot(240.0, 160.0, 7.0),
        dot(400.0, 160.0, 7.0),
        dot(400.0, 320.0, 7.0),
        dot(240.0, 320.0, 7.0),
    ];
    let mut extractor = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
    extractor.extract(&render(&square)).expect("four dots");
    let turned = moved(&square, 60.0_f64.to_radians(), 0.0, 0.0);
    assert_eq!(
        extractor.extract(&render(&turned[..3])),
        Err(VisionError::FeaturesLost { found: 3, cut: 0 })
    );
    let turned = moved(&square, 20.0_f64.to_radians(), 0.0, 0.0);
    let blobs = extractor.extract(&render(&turned)).expect("four dots");
    assert!(max_error(&blobs, &turned) < 0.2);
}

#[test]
fn empty_and_tiny_images_report_zero() {
    for (w, h) in [(0, 0), (0, 5), (5, 0), (1, 1), (2, 1), (3, 3)] {
        let image = RgbImage::from_pixel(w, h, Rgb([0, 255, 0]));
        let mut extractor = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
        assert_eq!(
            extractor.extract(&image),
            Err(VisionError::FeaturesLost { found: 0, cut: 0 })
        );
    }
}

#[test]
fn default_settings_are_valid() {
    assert_eq!(FeatureSettings::default().validate(), Ok(()));
}

#[test]
fn rejects_negative_min_area() {
    let settings = FeatureSettings {
        min_area_px: -1.0,
        ..FeatureSettings::default()
    };
    let error = FeatureExtractor::new(settings).expect_err("invalid");
    assert_eq!(
        error.to_string(),
        "feature setting `min_area_px` = -1 is invalid; valid: finite and ≥ 0"
    );
}

#[test]
fn rejects_max_area_below_min_area_and_nan_thresholds() {
    let cases = [
        (
            FeatureSettings {
                max_area_px: 10.0,
                ..FeatureSettings::default()
            },
            "max_area_px",
        ),
        (
            FeatureSettings {
                min_chromaticity: f64::NAN,
                ..FeatureSettings::default()
            },
            "min_chromaticity",
        ),
        (
            FeatureSettings {
                min_excess_green: 0.0,
                ..FeatureSettings::default()
            },
            "min_excess_green",
        ),
        (
            FeatureSettings {
                opening_radius_px: 51,
                ..FeatureSettings::default()
            },
            "opening_radius_px",
        ),
    ];
    for (settings, name) in cases {
        match settings.validate() {
            Err(VisionError::InvalidSetting { field, .. }) => assert_eq!(field, name),
            other => panic!("{name}: {other:?}"),
        }
    }
}

/// Noise or a flat colour, then random rectangles and discs, half of them in greens.
fn random_image(w: u32, h: u32, seed: u64) -> RgbImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noisy = rng.gen_bool(0.3);
    let flat = Rgb([rng.gen(), rng.gen(), rng.gen()]);
    let mut image = ImageBuffer::from_fn(w, h, |_, _| flat);
    if noisy {
        for p in image.pixels_mut() {
            *p = Rgb([rng.gen(), rng.gen(), rng.gen()]);
        }
    }
    if w == 0 || h == 0 {
        return image;
    }
    for _ in 0..rng.gen_range(0..12) {
        let colour = if rng.gen_bool(0.5) {
            Rgb([
                rng.gen_range(0..80),
                rng.gen_range(120..=255),
                rng.gen_range(0..80),
            ])
        } else {
            Rgb([rng.gen(), rng.gen(), rng.gen()])
        };
        let (cx, cy) = (rng.gen_range(0..w), rng.gen_range(0..h));
        let (rx, ry) = (
            rng.gen_range(0..w.max(2) / 2 + 1),
            rng.gen_range(0..h.max(2) / 2 + 1),
        );
        let disc = rng.gen_bool(0.5);
        for y in cy.saturating_sub(ry)..(cy + ry + 1).min(h) {
            for x in cx.saturating_sub(rx)..(cx + rx + 1).min(w) {
                let (dx, dy) = (f64::from(x) - f64::from(cx), f64::from(y) - f64::from(cy));
                if !disc || dx * dx + dy * dy <= f64::from(rx * rx) {
                    image.put_pixel(x, y, colour);
                }
            }
        }
    }
    image
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_images_never_panic_and_every_search_matches_the_full_frame_pipeline(
        w in 0u32..120,
        h in 0u32..90,
        seed in any::<u64>(),
        k in 0u8..3,
        ring in 0u8..4,
    ) {
        let image = random_image(w, h, seed);
        let _ = extract_full_frame(&image, &FeatureSettings::default());
        let _ = FeatureExtractor::new(FeatureSettings::default()).expect("valid").extract(&image);

        // Accept everything, so that every component the opening leaves is compared.
        let settings = FeatureSettings {
            opening_radius_px: k,
            centroid_ring_px: ring,
            min_area_px: 0.0,
            min_roundness: 0.0,
            ..FeatureSettings::default()
        };
        let pipeline = Pipeline::new(settings.clone()).expect("valid");
        let want = reference(&image, &settings);
        prop_assert_eq!(&pipeline.run(&image, &[]).0, &want);

        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        if w > 0 && h > 0 {
            let windows: Vec<Rect> = (0..rng.gen_range(1..5))
                .map(|_| {
                    let (x0, y0) = (rng.gen_range(0..w), rng.gen_range(0..h));
                    Rect { x0, y0, x1: rng.gen_range(x0 + 1..=w), y1: rng.gen_range(y0 + 1..=h) }
                })
                .collect();
            prop_assert_eq!(&pipeline.run(&image, &windows).0, &want);
        }
    }
}

#[test]
fn a_frame_disturbed_where_read_gives_the_features_of_the_whole_disturbed_frame() {
    use crate::vision::disturbance::CameraDisturbance;
    let mut rng = ChaCha8Rng::seed_from_u64(25);
    let base = pattern(&mut rng);
    let kinds = [
        (10.0, 0.0, 0.0),
        (0.0, 0.01, 0.0),
        (0.0, 0.0, 1.0),
        (10.0, 0.01, 1.0),
        (25.0, 0.03, 2.5),
    ];
    for (noise_sigma, salt_pepper, blur) in kinds {
        let d = CameraDisturbance {
            seed: 3,
            noise_sigma,
            salt_pepper,
            blur,
            ..Default::default()
        };
        let mut on_demand = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
        let mut whole = on_demand.clone();
        let mut frame = d.frame();
        for t in 0..12u64 {
            let t_f = t as f64;
            let clean = render(&moved(&base, 0.02 * t_f, 3.0 * t_f, -1.5 * t_f));
            frame.load(clean.clone(), t);
            let lazy = on_demand.extract_from(&mut frame);
            let mut full = clean.clone();
            d.apply(&mut full, t);
            assert_eq!(
                lazy,
                whole.extract(&full),
                "σ {noise_sigma}, salt {salt_pepper}, blur {blur}, frame {t}"
            );
            assert!(lazy.is_ok(), "σ {noise_sigma}, blur {blur}: {lazy:?}");
            assert_eq!(frame.full(), &full, "the saved frame is the one read");
        }
    }
}
