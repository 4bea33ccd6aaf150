//! FeatureSettings: the thresholds of the green-dot extractor, validated.

use super::VisionError;

/// Settings of the green-dot extractor; [`Default`] gives values for 640×480 renders of ~4–5 cm dots at ~2 m.
///
/// A pixel `(r, g, b)` is green when both `g / (r + g + b) ≥ min_chromaticity` and
/// `(g − max(r, b)) / 255 ≥ min_excess_green` hold. Checked by [`FeatureSettings::validate`], which
/// [`FeatureExtractor::new`](super::FeatureExtractor::new) and
/// [`extract_full_frame`](super::extract_full_frame) call.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureSettings {
    /// Lower bound on the green chromaticity `g / (r + g + b)` [-], in `[0, 1]`; default 0.45.
    ///
    /// Grey, white and black are 1/3 and the dot's rgb (0.1, 0.8, 0.1) is 0.8. Chromaticity is a ratio, so
    /// shading and exposure (which scale r, g, b together) do not move the mask boundary; 0.45 puts it where an
    /// anti-aliased rim pixel is a bit under half green.
    pub min_chromaticity: f64,
    /// Lower bound on the excess green `(g − max(r, b)) / 255` [-], in `(0, 1]`; default 0.08.
    ///
    /// Rejects dark pixels, whose chromaticity is noise (black has none at all), and any colour that is not
    /// greener than both its red and blue (orange, yellow, the robot's body).
    pub min_excess_green: f64,
    /// Radius `k` of the square (L∞) structuring element of the opening [px], at most 50; default 1 (3×3).
    ///
    /// Removes green specks smaller than `(2k+1) × (2k+1)`; 0 disables the opening.
    pub opening_radius_px: u8,
    /// Smallest accepted blob, as pixels of the opened mask [px²], ≥ 0; default 30 (a dot ~6 px across).
    pub min_area_px: f64,
    /// Largest accepted blob, as pixels of the opened mask [px²], ≥ `min_area_px`; default 5000 (~80 px across).
    pub max_area_px: f64,
    /// Lower bound on the roundness `ρ = √(λ_min / λ_max)` [-], in `[0, 1]`; default 0.6.
    ///
    /// `λ` are the eigenvalues of the blob's second-moment matrix, so ρ is the minor/major axis ratio of its
    /// moment ellipse: 1 for a disc (also one pitted by noise), `b/a` for an ellipse (a dot seen 53° off-axis
    /// is 0.6), 0.53 for a dot cut in half by the image border or an occluding edge, and small for strips.
    pub min_roundness: f64,
    /// Width of the rim around the opened blob whose pixels also count in the centroid [px], at most 50;
    /// default 3 (anti-aliasing plus a blur of σ ≈ 1 px).
    pub centroid_ring_px: u8,
    /// Margin around the last detections within which the next frame's dots are looked for first [px]; default 16.
    ///
    /// Only speed depends on it: if any candidate lies outside the windows (a dot moved further, or a new green
    /// object appeared), the frame is searched in full.
    pub window_margin_px: u32,
}

impl Default for FeatureSettings {
    fn default() -> Self {
        Self {
            min_chromaticity: 0.45,
            min_excess_green: 0.08,
            opening_radius_px: 1,
            min_area_px: 30.0,
            max_area_px: 5000.0,
            min_roundness: 0.6,
            centroid_ring_px: 3,
            window_margin_px: 16,
        }
    }
}

impl FeatureSettings {
    /// Checks every field; the error names the first bad field, its value and the valid range.
    pub fn validate(&self) -> Result<(), VisionError> {
        let bad = |field, value, valid| {
            Err(VisionError::InvalidSetting {
                field,
                value,
                valid,
            })
        };
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        if !unit(self.min_chromaticity) {
            return bad("min_chromaticity", self.min_chromaticity, "0 ≤ x ≤ 1");
        }
        if !(self.min_excess_green > 0.0 && self.min_excess_green <= 1.0) {
            return bad("min_excess_green", self.min_excess_green, "0 < x ≤ 1");
        }
        if self.opening_radius_px > MAX_RADIUS_PX {
            return bad(
                "opening_radius_px",
                self.opening_radius_px.into(),
                "0 ≤ k ≤ 50",
            );
        }
        if !(self.min_area_px >= 0.0 && self.min_area_px.is_finite()) {
            return bad("min_area_px", self.min_area_px, "finite and ≥ 0");
        }
        if self.max_area_px.is_nan() || self.max_area_px < self.min_area_px {
            return bad("max_area_px", self.max_area_px, "≥ min_area_px");
        }
        if !unit(self.min_roundness) {
            return bad("min_roundness", self.min_roundness, "0 ≤ x ≤ 1");
        }
        if self.centroid_ring_px > MAX_RADIUS_PX {
            return bad(
                "centroid_ring_px",
                self.centroid_ring_px.into(),
                "0 ≤ r ≤ 50",
            );
        }
        Ok(())
    }
}

/// Radii are capped well below 255 because imageproc's distance transform saturates at 255.
pub(super) const MAX_RADIUS_PX: u8 = 50;
