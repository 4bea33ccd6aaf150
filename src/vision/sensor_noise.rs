//! SensorNoise: the camera sensor's Gaussian noise and salt-and-pepper on a pixel, a pure function
//! of the run's seed, the frame's index and the pixel: one Philox4x32-10 block per pixel gives its
//! three channels' offsets and its salt-and-pepper draw.

use super::philox::{philox4x32, philox4x32_words};
use super::rounded_gaussian::RoundedGaussian;

/// Pixels whose Philox blocks are drawn side by side.
pub const LANES: usize = 8;

/// The offset that takes every 8-bit level to white (salt) and, negated, to black (pepper).
const SATURATE: i32 = 255;

/// A frame's sensor noise: what is added to each channel of each pixel before it is clamped.
#[derive(Debug, Clone)]
pub struct SensorNoise {
    key: [u32; 2],
    noise: Option<RoundedGaussian>,
    /// A pixel is salt or pepper when its draw's upper 31 bits are below this (0: never).
    salt_pepper: u32,
}

impl SensorNoise {
    /// Gaussian noise `noise_sigma` [levels] and a `salt_pepper` fraction of pixels black or
    /// white, drawn from `seed`.
    pub fn new(seed: u64, noise_sigma: f64, salt_pepper: f64) -> Self {
        SensorNoise {
            key: [seed as u32, (seed >> 32) as u32],
            noise: (noise_sigma > 0.0).then(|| RoundedGaussian::new(noise_sigma)),
            salt_pepper: (salt_pepper.clamp(0.0, 1.0) * f64::from(1u32 << 31)).round() as u32,
        }
    }

    /// Whether it changes any pixel.
    pub fn is_active(&self) -> bool {
        self.noise.is_some() || self.salt_pepper > 0
    }

    /// The Philox block of the pixel with raster index `pixel` in frame `index`.
    #[inline]
    pub fn block(&self, index: u64, pixel: u32) -> [u32; 4] {
        philox4x32([pixel, index as u32, (index >> 32) as u32, 0], self.key)
    }

    /// For each `x` of `xs`, `f(x, block of pixel row_start + x)` in frame `index`: the blocks
    /// drawn [`LANES`] at a time, word by word (a frame's counters share three words).
    #[inline(always)]
    pub fn each_block(
        &self,
        index: u64,
        row_start: u32,
        xs: &[u32],
        mut f: impl FnMut(u32, [u32; 4]),
    ) {
        let (lo, hi) = (index as u32, (index >> 32) as u32);
        for chunk in xs.chunks(LANES) {
            // A short last chunk draws for the row's first pixel in its empty lanes, and ignores
            // them.
            let mut pixels = [row_start; LANES];
            for (p, &x) in pixels.iter_mut().zip(chunk) {
                *p += x;
            }
            let d = philox4x32_words([pixels, [lo; LANES], [hi; LANES], [0; LANES]], self.key);
            for (lane, &x) in chunk.iter().enumerate() {
                f(x, d.map(|w| w[lane]));
            }
        }
    }

    /// The three channels' offsets of the pixel whose block is `d`: its Gaussian noise, or
    /// ±255 on every channel when the pixel is salt or pepper (which clamp to white or black
    /// whatever the pixel was).
    #[inline(always)]
    pub fn offsets(&self, d: [u32; 4]) -> [i32; 3] {
        if (d[3] >> 1) < self.salt_pepper {
            return [if d[3] & 1 == 1 { SATURATE } else { -SATURATE }; 3];
        }
        match &self.noise {
            Some(g) => [g.sample(d[0]), g.sample(d[1]), g.sample(d[2])],
            None => [0; 3],
        }
    }

    /// The [`offsets`](Self::offsets) of the pixels `xs × ys` of frame `index` (rows of `width`
    /// pixels), row by row, into `out` (cleared first; the fourth of each is 0).
    pub fn grid(&self, index: u64, width: u32, xs: &[u32], ys: &[u32], out: &mut Vec<[i16; 4]>) {
        out.clear();
        out.reserve(xs.len() * ys.len());
        for &y in ys {
            self.each_block(index, y * width, xs, |_, d| {
                let [r, g, b] = self.offsets(d);
                // Within ±255: the table stops there.
                out.push([r as i16, g as i16, b as i16, 0]);
            });
        }
    }
}

/// The three channel offsets of a pixel's stored offsets (the fourth lane is padding).
#[inline(always)]
pub fn channels(k: &[i16; 4]) -> [i32; 3] {
    [k[0], k[1], k[2]].map(i32::from)
}

/// `p + k` per channel, clamped to 0–255.
#[inline(always)]
pub fn shifted(p: [u8; 3], k: [i32; 3]) -> [u8; 3] {
    [0, 1, 2].map(|c| (i32::from(p[c]) + k[c]).clamp(0, 255) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Salt and pepper, as offsets, make every level white or black.
    #[test]
    fn salt_and_pepper_offsets_saturate_every_level() {
        for level in [0u8, 1, 127, 254, 255] {
            assert_eq!(shifted([level; 3], [SATURATE; 3]), [255; 3]);
            assert_eq!(shifted([level; 3], [-SATURATE; 3]), [0; 3]);
        }
    }

    /// A grid's offsets, drawn a row at a time, are each pixel's block drawn alone.
    #[test]
    fn a_grids_offsets_are_each_pixels_drawn_alone() {
        let noise = SensorNoise::new(3, 10.0, 0.2);
        let (width, xs, ys) = (
            50u32,
            [0u32, 3, 6, 9, 12, 15, 18, 21, 24, 49],
            [0u32, 7, 30],
        );
        let mut out = Vec::new();
        noise.grid(12, width, &xs, &ys, &mut out);
        assert_eq!(out.len(), xs.len() * ys.len());
        let mut salted = 0;
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                let [r, g, b] = noise.offsets(noise.block(12, y * width + x));
                salted += usize::from(r.abs() == SATURATE);
                let want = [r as i16, g as i16, b as i16, 0];
                assert_eq!(out[j * xs.len() + i], want, "({x}, {y})");
            }
        }
        // One pixel in five is salt or pepper: some of the 30 are.
        assert!(salted > 0);
    }
}
