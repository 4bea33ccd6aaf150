//! Camera disturbances that users study: blur, Gaussian pixel noise, salt and pepper, and lost
//! frames. A pixel's noise is a pure function of the seed, the frame's index and the pixel
//! (Philox4x32-10, see [`DisturbedFrame`]), and frame drops draw from the frame's own stream of a
//! seeded ChaCha8, so a run is bit-repeatable and a frame's noise does not depend on the others.

use image::RgbImage;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::disturbed_frame::DisturbedFrame;

/// The disturbances of a run's camera.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CameraDisturbance {
    /// Seed of the run.
    pub seed: u64,
    /// Gaussian noise σ per channel [intensity levels].
    pub noise_sigma: f64,
    /// Fraction of pixels set to black or white.
    pub salt_pepper: f64,
    /// Gaussian blur σ [px].
    pub blur: f64,
    /// Probability that a frame is lost.
    pub drop_probability: f64,
}

/// The generator's stream of the drop draws.
const DROP_STREAM: u64 = 1 << 62;

impl CameraDisturbance {
    /// Whether it changes anything.
    pub fn is_none(&self) -> bool {
        self.noise_sigma == 0.0
            && self.salt_pepper == 0.0
            && self.blur == 0.0
            && self.drop_probability == 0.0
    }

    fn rng(&self, stream: u64) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(stream);
        rng
    }

    /// Whether frame `index` is lost.
    pub fn dropped(&self, index: u64) -> bool {
        self.drop_probability > 0.0
            && self.rng(DROP_STREAM + index).gen::<f64>() < self.drop_probability
    }

    /// Whether it changes the pixels of the frames it does not drop.
    pub fn changes_pixels(&self) -> bool {
        self.noise_sigma > 0.0 || self.salt_pepper > 0.0 || self.blur > 0.0
    }

    /// A frame to load the rendered images into, computing their disturbance on demand.
    pub fn frame(&self) -> DisturbedFrame {
        DisturbedFrame::new(self.seed, self.noise_sigma, self.salt_pepper, self.blur)
    }

    /// Frame `index` as the disturbed camera delivers it: blurred (optics), then noisy (sensor).
    pub fn apply(&self, image: &mut RgbImage, index: u64) {
        if !self.changes_pixels() {
            return;
        }
        let mut frame = self.frame();
        frame.load(image.clone(), index);
        image.copy_from_slice(frame.full());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_the_sigma_asked_for_and_repeats_with_the_seed() {
        let d = CameraDisturbance {
            seed: 7,
            noise_sigma: 10.0,
            ..Default::default()
        };
        let flat = RgbImage::from_pixel(200, 200, image::Rgb([128, 128, 128]));
        let mut a = flat.clone();
        d.apply(&mut a, 3);
        let diffs: Vec<f64> = a.as_raw().iter().map(|&v| v as f64 - 128.0).collect();
        let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
        let sd =
            (diffs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / diffs.len() as f64).sqrt();
        assert!(
            mean.abs() < 0.2 && (sd - 10.0).abs() < 0.2,
            "mean {mean}, σ {sd}"
        );
        let mut b = flat.clone();
        d.apply(&mut b, 3);
        assert_eq!(a, b, "same seed and frame, same noise");
        let mut c = flat;
        d.apply(&mut c, 4);
        assert_ne!(a, c, "another frame, other noise");
    }

    #[test]
    fn salt_and_pepper_hits_the_fraction_asked_for_and_blur_smooths() {
        let d = CameraDisturbance {
            seed: 2,
            salt_pepper: 0.05,
            ..Default::default()
        };
        let mut img = RgbImage::from_pixel(200, 200, image::Rgb([128, 128, 128]));
        d.apply(&mut img, 0);
        let hit = img
            .pixels()
            .filter(|p| p.0 == [0; 3] || p.0 == [255; 3])
            .count();
        assert!((hit as f64 / 40_000.0 - 0.05).abs() < 0.005, "{hit}");
        // A sharp edge spreads over a few σ of blur.
        let edge = RgbImage::from_fn(40, 10, |x, _| {
            if x < 20 {
                image::Rgb([0; 3])
            } else {
                image::Rgb([255; 3])
            }
        });
        let mut blurred = edge.clone();
        CameraDisturbance {
            blur: 2.0,
            ..Default::default()
        }
        .apply(&mut blurred, 0);
        let mid = blurred.get_pixel(19, 5).0[0];
        assert!((60..200).contains(&mid), "{mid}");
        assert!(blurred.get_pixel(2, 5).0[0] < 5 && blurred.get_pixel(37, 5).0[0] > 250);
    }

    #[test]
    fn drops_happen_at_the_rate_asked_for() {
        let d = CameraDisturbance {
            seed: 1,
            drop_probability: 0.3,
            ..Default::default()
        };
        let n = (0..10_000).filter(|&i| d.dropped(i)).count();
        assert!((n as f64 / 10_000.0 - 0.3).abs() < 0.015, "{n}");
    }
}
