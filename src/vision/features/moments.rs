//! Moments: pixel count, integer moments and roundness of one labelled component.

use super::crop::Rect;

/// Pixel count, integer moments and bounding box of one labelled component, in image coordinates.
#[derive(Debug, Clone, Copy)]
pub(super) struct Moments {
    pub(super) count: u64,
    pub(super) sx: i64,
    pub(super) sy: i64,
    pub(super) sxx: i64,
    pub(super) syy: i64,
    pub(super) sxy: i64,
    pub(super) bbox: Rect,
    pub(super) first: u64,
}

impl Moments {
    pub(super) const EMPTY: Moments = Moments {
        count: 0,
        sx: 0,
        sy: 0,
        sxx: 0,
        syy: 0,
        sxy: 0,
        bbox: Rect {
            x0: u32::MAX,
            y0: u32::MAX,
            x1: 0,
            y1: 0,
        },
        first: 0,
    };

    pub(super) fn add(&mut self, x: u32, y: u32, width: u32) {
        if self.count == 0 {
            self.first = u64::from(y) * u64::from(width) + u64::from(x);
        }
        self.count += 1;
        let (xi, yi) = (i64::from(x), i64::from(y));
        self.sx += xi;
        self.sy += yi;
        self.sxx += xi * xi;
        self.syy += yi * yi;
        self.sxy += xi * yi;
        self.bbox.x0 = self.bbox.x0.min(x);
        self.bbox.y0 = self.bbox.y0.min(y);
        self.bbox.x1 = self.bbox.x1.max(x + 1);
        self.bbox.y1 = self.bbox.y1.max(y + 1);
    }

    /// `ρ = √(λ_min / λ_max)`, the axis ratio of the second-moment ellipse, each pixel a unit square (the 1/12).
    ///
    /// Unlike `4π·area/perimeter²` or area over ellipse area, it ignores holes, so a dot pitted by
    /// salt-and-pepper noise still scores ≈ 1.
    pub(super) fn roundness(&self) -> f64 {
        // Integer central moments (n·Σx² − (Σx)²) are exact, so every crop computes bit-identical values.
        let n = i128::from(self.count);
        let central = |sab: i64, sa: i64, sb: i64| {
            (n * i128::from(sab) - i128::from(sa) * i128::from(sb)) as f64 / (n * n) as f64
        };
        let cxx = central(self.sxx, self.sx, self.sx) + 1.0 / 12.0;
        let cyy = central(self.syy, self.sy, self.sy) + 1.0 / 12.0;
        let cxy = central(self.sxy, self.sx, self.sy);
        let half_diff = 0.5 * (cxx - cyy);
        let spread = (half_diff * half_diff + cxy * cxy).sqrt();
        let mean = 0.5 * (cxx + cyy);
        ((mean - spread).max(0.0) / (mean + spread)).sqrt()
    }
}
