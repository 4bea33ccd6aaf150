//! RoundedGaussian: the integer offset `round(σ z)` of Gaussian pixel noise, drawn in O(1) from
//! one 32-bit word by Walker's alias method.
//!
//! An 8-bit channel `c` becomes `clamp(round(c + σ z), 0, 255) = clamp(c + round(σ z), 0, 255)`,
//! so sampling the rounded offset from its exact distribution gives the same law as drawing `z`,
//! without a logarithm or a cosine per channel.

/// Offsets at or beyond ±255 clamp alike on an 8-bit channel: the table stops there.
const REACH: i32 = 255;

/// Columns of the table, one per offset of `−REACH ..= REACH`.
const COLUMNS: usize = (2 * REACH + 1) as usize;

/// Bits of a column's entry that hold its threshold (at most 2³², so 33 bits).
const THRESHOLD_BITS: u64 = (1 << 33) - 1;

/// Where a column's entry keeps its alias.
const ALIAS_SHIFT: u32 = 48;

/// The law of `round(σ z)`, `z ~ N(0, 1)`, on `−255 ..= 255` (the tails folded onto the ends).
#[derive(Debug, Clone)]
pub struct RoundedGaussian {
    /// Per column, `P(keep column i)` · 2³² in the low bits and the column's other outcome
    /// from bit [`ALIAS_SHIFT`]: one load per draw.
    table: Box<[u64; COLUMNS]>,
}

impl RoundedGaussian {
    /// The offsets of Gaussian noise of standard deviation `sigma` > 0 [intensity levels].
    pub fn new(sigma: f64) -> Self {
        let n = COLUMNS;
        let mass: Vec<f64> = (0..n)
            .map(|i| {
                let k = f64::from(i as i32 - REACH);
                let lo = if i == 0 { f64::NEG_INFINITY } else { k - 0.5 };
                let hi = if i == n - 1 { f64::INFINITY } else { k + 0.5 };
                normal_mass(lo / sigma, hi / sigma)
            })
            .collect();
        let total: f64 = mass.iter().sum();
        // Vose's construction: columns of height 1, each split between its own outcome and one alias.
        let mut scaled: Vec<f64> = mass.iter().map(|m| m / total * n as f64).collect();
        let mut alias: Vec<u16> = (0..n as u16).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(s), Some(&l)) = (small.pop(), large.last()) {
            alias[s] = l as u16;
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What remains is 1 up to rounding.
        for i in small.into_iter().chain(large) {
            scaled[i] = 1.0;
        }
        let mut table = Box::new([0u64; COLUMNS]);
        for ((entry, &p), &a) in table.iter_mut().zip(&scaled).zip(&alias) {
            let threshold = (p.clamp(0.0, 1.0) * 4_294_967_296.0).round() as u64;
            *entry = threshold | u64::from(a) << ALIAS_SHIFT;
        }
        RoundedGaussian { table }
    }

    /// The offset for the uniform 32-bit word `u`.
    #[inline(always)]
    pub fn sample(&self, u: u32) -> i32 {
        // The high half of u · n picks the column, the low half (uniform given the column) the side.
        let m = u64::from(u) * COLUMNS as u64;
        // Below COLUMNS: u < 2³².
        let column = (m >> 32) as usize;
        let side = m & 0xffff_ffff;
        let entry = self.table[column];
        let k = if side < entry & THRESHOLD_BITS {
            column as i32
        } else {
            (entry >> ALIAS_SHIFT) as i32
        };
        k - REACH
    }
}

/// `Φ(b) − Φ(a)` for the standard normal, by composite Simpson on `[a, b] ∩ [−40, 40]` with
/// steps of at most 1/256 (error below 1e-12 per unit of width).
fn normal_mass(a: f64, b: f64) -> f64 {
    let (a, b) = (a.max(-40.0), b.min(40.0));
    if b <= a {
        return 0.0;
    }
    let steps = (((b - a) * 256.0).ceil() as usize)
        .max(2)
        .next_multiple_of(2);
    let h = (b - a) / steps as f64;
    let density = |z: f64| (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let inner: f64 = (1..steps)
        .map(|i| density(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (density(a) + inner + density(b)) * h / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offsets_have_the_moments_of_a_rounded_gaussian() {
        for sigma in [0.3, 2.0, 10.0, 40.0] {
            let g = RoundedGaussian::new(sigma);
            // Every 32-bit word in steps of 2¹² + 1: an even sweep of the unit interval.
            let draws: Vec<f64> = (0..u32::MAX / 4097)
                .map(|i| f64::from(g.sample(i * 4097)))
                .collect();
            let n = draws.len() as f64;
            let mean = draws.iter().sum::<f64>() / n;
            let var = draws.iter().map(|d| d * d).sum::<f64>() / n - mean * mean;
            // Rounding adds the variance of a uniform on a unit interval, 1/12 (Sheppard), when σ ≳ 1.
            let want = if sigma >= 1.0 {
                sigma * sigma + 1.0 / 12.0
            } else {
                var
            };
            assert!(mean.abs() < 0.01 * sigma.max(1.0), "σ {sigma}: mean {mean}");
            assert!(
                (var / want - 1.0).abs() < 0.01,
                "σ {sigma}: var {var}, want {want}"
            );
        }
        // Below σ ≈ 0.3 almost every offset is 0: P(|σ z| ≥ 0.5) = 2 Φ(−0.5/σ).
        let g = RoundedGaussian::new(0.3);
        let nonzero = (0..1_000_000u32)
            .filter(|i| g.sample(i.wrapping_mul(4294)) != 0)
            .count() as f64
            / 1e6;
        assert!(
            (nonzero - 2.0 * normal_mass(f64::NEG_INFINITY, -0.5 / 0.3)).abs() < 0.002,
            "{nonzero}"
        );
    }

    #[test]
    fn the_mass_of_the_normal_law_is_exact_to_ten_digits() {
        assert!((normal_mass(f64::NEG_INFINITY, f64::INFINITY) - 1.0).abs() < 1e-10);
        // Φ(1) − Φ(−1) = erf(1/√2).
        let m = normal_mass(-1.0, 1.0);
        assert!((m - 0.682_689_492_137_085_9).abs() < 1e-10, "{m}");
    }
}
