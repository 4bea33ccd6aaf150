//! A disturbed frame's bytes are pinned: the digests were recorded with main's code at 0190d9e
//! (the first counter-based stream), so a faster generator, alias table or blur that changes one
//! pixel of one frame fails here, before it changes a run's features.

use floatsim::vision::disturbance::CameraDisturbance;
use image::{Rgb, RgbImage};

/// FNV-1a of bytes.
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

#[test]
fn disturbed_frames_keep_the_noise_stream_of_their_seed() {
    // An odd size, so that rows, tiles and lanes all end short.
    let image = RgbImage::from_fn(97, 61, |x, y| {
        Rgb([(x * 7 + y) as u8, (100 + y * 2) as u8, (x * y) as u8])
    });
    let cases = [
        ((10.0, 0.01, 1.0), 0xe615_4378_8334_2e46u64),
        ((10.0, 0.0, 0.0), 0xaf9d_33a1_1761_a9a6),
        ((0.0, 0.05, 0.0), 0x8419_c5f1_00c5_9235),
        ((3.0, 0.0, 2.0), 0x8c9d_23bf_4e3e_3033),
    ];
    for ((noise_sigma, salt_pepper, blur), want) in cases {
        let disturbance = CameraDisturbance {
            seed: 0x1234_5678_9abc,
            noise_sigma,
            salt_pepper,
            blur,
            ..Default::default()
        };
        let mut frame = image.clone();
        disturbance.apply(&mut frame, 7);
        assert_eq!(
            fnv(frame.as_raw()),
            want,
            "σ {noise_sigma}, salt and pepper {salt_pepper}, blur {blur}: frame 7 of seed \
             0x1234_5678_9abc is no longer the recorded one"
        );
    }
}
