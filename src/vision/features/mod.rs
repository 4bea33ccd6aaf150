//! Four green point features: colour threshold, opening, blob labelling, sub-pixel centroids and tracking.
//!
//! The pipeline is the paper's (Sect. V): (i) a colour threshold isolates green, (ii) an opening (erosion then
//! dilation) removes salt-and-pepper noise, (iii) blob detection extracts the points. Here (iii) is 8-connected
//! labelling, an area and a roundness filter, and a greenness-weighted centroid. Exactly four blobs become the
//! features `s` of the visual servo; any other count is [`VisionError::FeaturesLost`], never four wrong points.
//!
//! Speed comes from running that exact pipeline only on crops. A scan of a sparse grid (step `2k+1`) puts a
//! candidate in every blob the opening can leave; the candidates are grouped (by the previous detection's
//! windows when tracking, else by labelling the grid), each group gets a crop, and a crop grows until every
//! component in it lies clear of its border, near which the opening is not exact. The result is therefore
//! bit-identical to the pipeline run on the whole frame (the tests check it, also for arbitrary windows), at
//! a fraction of the cost: a grid scan plus four small crops.

mod centroid;
mod crop;
mod matching;
mod moments;
mod pipeline;
mod settings;
#[cfg(test)]
mod tests;
mod tracker;

use image::RgbImage;
use thiserror::Error;

use super::pixel::PixelPoint;
use matching::best_assignment;
use pipeline::{Detection, Pipeline};

pub use matching::angle_order;
pub use settings::FeatureSettings;
pub use tracker::FeatureExtractor;

/// Errors of the vision area.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VisionError {
    /// The image did not contain exactly four green dots that passed the area and roundness filters.
    #[error("features lost: expected 4 green dots, found {found}{}", cut_note(*.cut))]
    FeaturesLost {
        /// Number of accepted blobs.
        found: usize,
        /// Blobs that passed the filters but are cut by the image border, not counted in `found`.
        cut: usize,
    },
    /// A [`FeatureSettings`] field is out of range.
    #[error("feature setting `{field}` = {value} is invalid; valid: {valid}")]
    InvalidSetting {
        /// Name of the field, as spelled in [`FeatureSettings`].
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The valid range.
        valid: &'static str,
    },
}

/// One detected green dot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Sub-pixel centre [px]: the centroid of the dot's pixels weighted by their green coverage.
    pub centre: PixelPoint,
    /// Green coverage `Σ w` [px²]: the area of the dot counting anti-aliased rim pixels fractionally.
    pub area_px: f64,
}

/// Finds all green blobs in `image` that pass the filters, in raster order of their first pixel.
///
/// For diagnostics (e.g. printing what was seen when features are lost); fails only on invalid `settings`.
pub fn detect_blobs(
    image: &RgbImage,
    settings: &FeatureSettings,
) -> Result<Vec<Blob>, VisionError> {
    let pipeline = Pipeline::new(settings.clone())?;
    let (detections, _) = pipeline.run(image, &[]);
    Ok(detections
        .into_iter()
        .filter(|d| !d.cut)
        .map(|d| d.blob)
        .collect())
}

/// Extracts the four features from one image with no history, ordered by [`order_by_angle`].
///
/// For one-off images (`floatsim features IMAGE.png`). Fails with [`VisionError::FeaturesLost`] unless exactly
/// four blobs are accepted, and with [`VisionError::InvalidSetting`] on invalid `settings`.
pub fn extract_full_frame(
    image: &RgbImage,
    settings: &FeatureSettings,
) -> Result<[Blob; 4], VisionError> {
    let pipeline = Pipeline::new(settings.clone())?;
    let (detections, _) = pipeline.run(image, &[]);
    let blobs = four(detections)?.map(|d| d.blob);
    Ok(order_by_angle(blobs))
}

/// Orders four blobs by their angle around their mean, clockwise on screen, starting from the left (−u).
///
/// The angle is `atan2(v − v̄, u − ū)` with v down, so increasing angle is clockwise on screen. Starting at
/// the left puts an upright square pattern in the order top-left, top-right, bottom-right, bottom-left, and
/// the start ray bisects the bottom-left and top-left dots, so the order survives rotations of up to ±45°.
/// Ties keep the input order.
pub fn order_by_angle(blobs: [Blob; 4]) -> [Blob; 4] {
    angle_order(&blobs.map(|b| b.centre)).map(|i| blobs[i])
}

/// Reorders four blobs so that blob `i` of the result is the one assigned to `reference[i]`.
///
/// The assignment minimises `Σᵢ |centreᵢ − referenceᵢ|²` over all 24 permutations (exact, and cheap for four).
/// Because the cost is squared, the assignment is unchanged by translating or scaling the blobs as a whole, so
/// `reference` can be the previous detection (tracking) or the desired features `s_d` (for a pattern within
/// ±45° of its desired orientation). Ties go to the first permutation in lexicographic order.
pub fn match_to(blobs: [Blob; 4], reference: &[PixelPoint; 4]) -> [Blob; 4] {
    let order = best_assignment(&blobs.map(|b| b.centre), reference);
    order.map(|i| blobs[i])
}

/// Exactly four whole detections, or [`VisionError::FeaturesLost`] with the counts.
///
/// A dot cut by the image border counts as lost: the centroid of its visible part is biased towards the
/// image centre (by 3–4 px for a quarter dot), and a biased feature would be servoed to a wrong pose.
fn four(mut detections: Vec<Detection>) -> Result<[Detection; 4], VisionError> {
    let all = detections.len();
    detections.retain(|d| !d.cut);
    let found = detections.len();
    <[Detection; 4]>::try_from(detections).map_err(|_| VisionError::FeaturesLost {
        found,
        cut: all - found,
    })
}

/// The tail of the lost-features message: how many dots the border cut.
fn cut_note(cut: usize) -> String {
    match cut {
        0 => String::new(),
        1 => " (and 1 cut by the image border, not counted)".into(),
        n => format!(" (and {n} cut by the image border, not counted)"),
    }
}
