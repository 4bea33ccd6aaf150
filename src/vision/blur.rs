//! BlurKernel: the camera's optical blur, a Gaussian in 10-bit fixed point, separable and exact.
//!
//! The 2-D weights are products `w_i · w_j` of 1-D integer weights summing to 2¹⁰, and sums are
//! kept whole until one final rounding, so blurring one pixel alone and a region row-then-column
//! give the same byte, and only the pixels something reads need to be blurred.

/// Fixed-point bits of a 1-D weight.
const BITS: u32 = 10;

/// A Gaussian kernel of σ [px], radius `⌈3σ⌉`, with borders replicated.
#[derive(Debug, Clone)]
pub struct BlurKernel {
    weights: Vec<u32>,
}

impl BlurKernel {
    /// The kernel of standard deviation `sigma` > 0 [px].
    pub fn new(sigma: f64) -> Self {
        let radius = (3.0 * sigma).ceil().max(1.0) as i64;
        let g: Vec<f64> = (-radius..=radius)
            .map(|i| (-0.5 * (i as f64 / sigma).powi(2)).exp())
            .collect();
        let total: f64 = g.iter().sum();
        let mut weights: Vec<u32> = g
            .iter()
            .map(|x| (x / total * f64::from(1u32 << BITS)).round() as u32)
            .collect();
        // Exactly 2¹⁰ in all, so a flat image stays flat: the centre takes up the rounding.
        let sum: u32 = weights.iter().sum();
        let centre = radius as usize;
        weights[centre] = (weights[centre] + (1 << BITS)).saturating_sub(sum);
        BlurKernel { weights }
    }

    /// Radius [px].
    pub fn radius(&self) -> u32 {
        (self.weights.len() / 2) as u32
    }

    /// The 1-D weights, `w_{−r} … w_r`, summing to 2¹⁰.
    pub fn weights(&self) -> &[u32] {
        &self.weights
    }

    /// The unrounded horizontal sums `Σ_i w_i c(x + i)` of row `row` (RGB, `width` pixels) at
    /// columns `xs`, appended to `out` (3 per pixel).
    pub fn horizontal(&self, row: &[u8], width: u32, xs: std::ops::Range<u32>, out: &mut Vec<u32>) {
        let r = i64::from(self.radius());
        let last = i64::from(width) - 1;
        let start = out.len();
        out.resize(start + xs.len() * 3, 0);
        let sums = &mut out[start..];
        // The columns whose taps all lie in the row, tap by tap over their bytes (loops that
        // vectorise); integer sums, so the order of the terms does not change them.
        let inner = i64::from(xs.start).max(r)..i64::from(xs.end).min(last - r + 1);
        if !inner.is_empty() {
            let n = (inner.end - inner.start) as usize * 3;
            let into = &mut sums[(inner.start - i64::from(xs.start)) as usize * 3..][..n];
            for (j, &w) in self.weights.iter().enumerate() {
                let taps = &row[(inner.start - r) as usize * 3 + j * 3..][..n];
                for (a, &p) in into.iter_mut().zip(taps) {
                    *a += w * u32::from(p);
                }
            }
        }
        // The columns near the row's ends, with the edge pixels repeated.
        for x in xs.clone().filter(|&x| !inner.contains(&i64::from(x))) {
            let acc = &mut sums[(x - xs.start) as usize * 3..][..3];
            for (i, &w) in self.weights.iter().enumerate() {
                let at = (i64::from(x) - r + i as i64).clamp(0, last) as usize * 3;
                for c in 0..3 {
                    acc[c] += w * u32::from(row[at + c]);
                }
            }
        }
    }

    /// The blurred byte from the vertical combination `Σ_j w_j h_j` of horizontal sums.
    #[inline]
    pub fn round(sum: u32) -> u8 {
        // Σ w_i w_j = 2²⁰ and c ≤ 255, so the sum is below 2²⁸ and the result at most 255.
        ((sum + (1 << (2 * BITS - 1))) >> (2 * BITS)) as u8
    }

    /// Pixel `(x, y)` of an RGB image of `width × height` (bytes `rgb`), blurred alone.
    pub fn pixel(&self, rgb: &[u8], width: u32, height: u32, x: u32, y: u32) -> [u8; 3] {
        let r = i64::from(self.radius());
        let (row_bytes, last_x, last_y) = (
            width as usize * 3,
            i64::from(width) - 1,
            i64::from(height) - 1,
        );
        let mut sum = [0u32; 3];
        let (x0, y0) = (i64::from(x) - r, i64::from(y) - r);
        if x0 >= 0 && x0 + 2 * r <= last_x && y0 >= 0 && y0 + 2 * r <= last_y {
            // Away from the borders the taps are contiguous runs: the same whole sums, without
            // a clamp per tap.
            let n = self.weights.len();
            for (j, &wj) in self.weights.iter().enumerate() {
                let at = (y0 as usize + j) * row_bytes + x0 as usize * 3;
                let mut h = [0u32; 3];
                for (&wi, p) in self.weights.iter().zip(rgb[at..at + n * 3].chunks_exact(3)) {
                    h[0] += wi * u32::from(p[0]);
                    h[1] += wi * u32::from(p[1]);
                    h[2] += wi * u32::from(p[2]);
                }
                for c in 0..3 {
                    sum[c] += wj * h[c];
                }
            }
            return sum.map(Self::round);
        }
        for (j, &wj) in self.weights.iter().enumerate() {
            let y = (i64::from(y) + j as i64 - r).clamp(0, last_y) as usize;
            let row = &rgb[y * row_bytes..(y + 1) * row_bytes];
            let mut h = [0u32; 3];
            for (i, &wi) in self.weights.iter().enumerate() {
                let at = (i64::from(x) + i as i64 - r).clamp(0, last_x) as usize * 3;
                for c in 0..3 {
                    h[c] += wi * u32::from(row[at + c]);
                }
            }
            for c in 0..3 {
                sum[c] += wj * h[c];
            }
        }
        sum.map(Self::round)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_one_and_fall_off_as_a_gaussian() {
        for sigma in [0.1, 1.0, 2.5, 20.0] {
            let k = BlurKernel::new(sigma);
            assert_eq!(k.weights().iter().sum::<u32>(), 1 << BITS, "σ {sigma}");
            assert_eq!(k.radius(), (3.0 * sigma).ceil().max(1.0) as u32);
        }
        let k = BlurKernel::new(1.0);
        let w = k.weights();
        // e^(−1/2) between the centre and its neighbour, to the 10-bit rounding.
        assert!((f64::from(w[4]) / f64::from(w[3]) - (-0.5f64).exp()).abs() < 0.01);
    }

    /// A pixel blurred alone, away from the borders or near them, is the weighted sum over the
    /// replicated-border image.
    #[test]
    fn a_pixel_blurred_alone_is_the_sum_over_the_replicated_image() {
        let (w, h) = (23u32, 17u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 37 % 251) as u8).collect();
        for sigma in [1.0, 2.0] {
            let k = BlurKernel::new(sigma);
            let r = i64::from(k.radius());
            for y in 0..h {
                for x in 0..w {
                    let mut sum = [0u32; 3];
                    for (j, &wj) in k.weights().iter().enumerate() {
                        for (i, &wi) in k.weights().iter().enumerate() {
                            let px = (i64::from(x) + i as i64 - r).clamp(0, i64::from(w) - 1);
                            let py = (i64::from(y) + j as i64 - r).clamp(0, i64::from(h) - 1);
                            let at = (py as usize * w as usize + px as usize) * 3;
                            for c in 0..3 {
                                sum[c] += wj * wi * u32::from(rgb[at + c]);
                            }
                        }
                    }
                    let want = sum.map(BlurKernel::round);
                    assert_eq!(k.pixel(&rgb, w, h, x, y), want, "σ {sigma}, ({x}, {y})");
                }
            }
        }
    }
}
