//! The stack parser and the feature extractor return errors, never panic, on any input; the
//! unit tests in src/control/stack/ and src/vision/features.rs cover random strings over the
//! stack alphabet and random images; these add arbitrary Unicode, mutations of valid stacks,
//! frame sequences through the tracker, arbitrary settings and undecodable image files.

mod common;

use floatsim::control::controller::vocabulary;
use floatsim::control::stack::{parse, StackError};
use floatsim::vision::features::{extract_full_frame, FeatureExtractor, FeatureSettings};
use proptest::prelude::*;

const PAPER: [&str; 4] = [
    "VS << JOINTS",
    "VS << (CMC + JOINTS)",
    "(VS / P) << (CMC + JOINTS)",
    "VS << (CONT + JOINTS)",
];

/// An error's span lies inside the text on character boundaries, and its caret sits under it.
fn check_error(text: &str, e: &StackError) -> Result<(), TestCaseError> {
    prop_assert!(e.position + e.length <= text.len());
    prop_assert!(text.is_char_boundary(e.position));
    prop_assert!(text.is_char_boundary(e.position + e.length));
    let shown = e.to_string();
    let caret = shown.lines().nth(2).unwrap_or_default();
    let column = text[..e.position].chars().count();
    prop_assert!(
        caret.starts_with(&format!("  {}^", " ".repeat(column))),
        "caret line {:?} for position {} in {:?}",
        caret,
        e.position,
        text
    );
    Ok(())
}

fn check_parse(text: &str) -> Result<(), TestCaseError> {
    match parse(text, &vocabulary()) {
        Ok(stack) => prop_assert_eq!(parse(&stack.to_string(), &vocabulary()), Ok(stack)),
        Err(e) => check_error(text, &e)?,
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_unicode_never_panics_the_stack_parser(text in "\\PC{0,60}") {
        check_parse(&text)?;
    }

    #[test]
    fn any_edit_of_a_paper_stack_never_panics_the_stack_parser(
        which in 0usize..4,
        at in any::<prop::sample::Index>(),
        edit in 0u8..3,
        c in prop::sample::select(&['(', ')', '/', '+', '<', '*', ' ', '0', '.', 'e', 'V', 'é', '\t'][..]),
    ) {
        let base = PAPER[which];
        let i = at.index(base.len() + 1);
        let mut text = base.to_string();
        match edit {
            0 => text.insert(i, c),
            1 if i < base.len() => { text.remove(i); }
            _ if i < base.len() => text.replace_range(i..i + 1, &c.to_string()),
            _ => text.push(c),
        }
        check_parse(&text)?;
    }

    #[test]
    fn arbitrary_settings_are_refused_by_name_or_work_without_panicking(
        // Half in range, half anything (NaN, infinities, huge, negative).
        chroma in prop_oneof![0.0..=1.0, any::<f64>()],
        excess in prop_oneof![0.01..=1.0, any::<f64>()],
        opening in prop_oneof![0u8..=8, any::<u8>()],
        min_area in prop_oneof![0.0..100.0, any::<f64>()],
        max_area in prop_oneof![100.0..1e4, any::<f64>()],
        roundness in prop_oneof![0.0..=1.0, any::<f64>()],
        ring in prop_oneof![0u8..=8, any::<u8>()],
        margin in prop_oneof![0u32..64, any::<u32>()],
    ) {
        let settings = FeatureSettings {
            min_chromaticity: chroma,
            min_excess_green: excess,
            opening_radius_px: opening,
            min_area_px: min_area,
            max_area_px: max_area,
            min_roundness: roundness,
            centroid_ring_px: ring,
            window_margin_px: margin,
        };
        let image = common::green_dots(64, 48, 7, &[(10.0, 10.0, 4.0), (50.0, 10.0, 4.0), (50.0, 38.0, 4.0), (10.0, 38.0, 4.0)]);
        match FeatureExtractor::new(settings.clone()) {
            Err(e) => {
                let text = e.to_string();
                prop_assert!(text.starts_with("feature setting `") && text.contains("; valid: "), "{}", text);
            }
            Ok(mut x) => {
                let _ = x.extract(&image);
                let _ = x.extract(&image);
                let _ = extract_full_frame(&image, &settings);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn frame_sequences_of_changing_sizes_never_panic_the_tracker(
        frames in prop::collection::vec(
            (0u32..200, 0u32..150, any::<u8>(), prop::collection::vec((0.0..200.0f64, 0.0..150.0f64, 1.0..12.0f64), 0..7)),
            1..6,
        ),
    ) {
        let mut tracker = FeatureExtractor::new(FeatureSettings::default()).unwrap();
        // First a clean view of four dots, so that the tracker has history and search windows.
        let four = [(40.0, 40.0, 8.0), (160.0, 40.0, 8.0), (160.0, 110.0, 8.0), (40.0, 110.0, 8.0)];
        let found = tracker.extract(&common::green_dots(200, 150, 0, &four));
        prop_assert!(found.is_ok(), "{:?}", found);
        for (w, h, seed, discs) in frames {
            let image = common::green_dots(w, h, seed, &discs);
            if let Ok(blobs) = tracker.extract(&image) {
                for b in blobs {
                    prop_assert!(b.centre.u >= -0.5 && b.centre.u <= f64::from(w) - 0.5);
                    prop_assert!(b.centre.v >= -0.5 && b.centre.v <= f64::from(h) - 0.5);
                }
            }
        }
    }
}

#[test]
fn truncated_or_corrupted_png_files_exit_with_status_2_never_a_panic() {
    let tmp = common::tempdir();
    let four = [
        (40.0, 40.0, 8.0),
        (160.0, 40.0, 8.0),
        (160.0, 110.0, 8.0),
        (40.0, 110.0, 8.0),
    ];
    let mut png = Vec::new();
    common::green_dots(200, 150, 0, &four)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let whole = tmp.path().join("whole.png");
    std::fs::write(&whole, &png).unwrap();
    let o = common::floatsim(&["features", whole.to_str().unwrap()]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));

    // Cut before the image data ends: never decodable.
    for (i, n) in [8, 16, 33, 60, png.len() / 2].into_iter().enumerate() {
        let path = tmp.path().join(format!("cut{i}.png"));
        std::fs::write(&path, &png[..n]).unwrap();
        let o = common::floatsim(&["features", path.to_str().unwrap()]);
        let err = common::stderr(&o);
        assert_eq!(common::exit_code(&o), 2, "cut at {n}: {err}");
        assert!(
            err.starts_with(&format!(
                "floatsim: error: '{}' is not a PNG image: ",
                path.display()
            )),
            "cut at {n}: {err}"
        );
    }
    // Flipped bits anywhere: a decoding error (2), or an image with or without the dots (0, 3).
    for i in (8..png.len()).step_by(png.len() / 12) {
        let mut bad = png.clone();
        bad[i] ^= 0x5a;
        let path = tmp.path().join(format!("flip{i}.png"));
        std::fs::write(&path, &bad).unwrap();
        let o = common::floatsim(&["features", path.to_str().unwrap()]);
        assert!(
            [0, 2, 3].contains(&common::exit_code(&o)),
            "byte {i} flipped: {}",
            common::stderr(&o)
        );
    }
}
