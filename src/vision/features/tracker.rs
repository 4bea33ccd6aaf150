//! FeatureExtractor: the pipeline frame after frame, with each dot's identity kept.

use image::RgbImage;

use super::crop::Rect;
use super::matching::{angle_order, best_assignment};
use super::pipeline::{Detection, Pipeline, SearchPath};
use super::{four, Blob, FeatureSettings, VisionError};
use crate::vision::pixel::PixelPoint;
use crate::vision::pixel_source::{Clean, PixelSource};

/// Tracks the four green dots from frame to frame: same pipeline as [`extract_full_frame`](super::extract_full_frame), plus identity.
///
/// The first detection (or the first after [`reset`](Self::reset)) is ordered by [`order_by_angle`](super::order_by_angle), or
/// matched to the points given to [`reset_to`](Self::reset_to). Each later detection is matched to the previous
/// one with [`match_to`](super::match_to), so a dot keeps its index when the pattern rotates or two dots pass each other's
/// angular position. A failed frame keeps the history, so identity survives brief occlusions. The previous
/// detection also gives the search windows; results never depend on them.
#[derive(Debug, Clone)]
pub struct FeatureExtractor {
    pipeline: Pipeline,
    previous: Option<[Detection; 4]>,
    reference: Option<[PixelPoint; 4]>,
    pub(super) last_path: SearchPath,
}

impl FeatureExtractor {
    /// An extractor with no history; fails with [`VisionError::InvalidSetting`] naming a bad field.
    pub fn new(settings: FeatureSettings) -> Result<Self, VisionError> {
        Ok(Self {
            pipeline: Pipeline::new(settings)?,
            previous: None,
            reference: None,
            last_path: SearchPath::FullFrame,
        })
    }

    /// The settings this extractor was built with.
    pub fn settings(&self) -> &FeatureSettings {
        &self.pipeline.settings
    }

    /// Extracts the four features `s` (4 × [`Blob`], index = dot identity) from `image`.
    ///
    /// Fails with [`VisionError::FeaturesLost`] unless exactly four blobs are accepted; empty and tiny images
    /// give `found: 0`.
    pub fn extract(&mut self, image: &RgbImage) -> Result<[Blob; 4], VisionError> {
        self.extract_from(&mut Clean(image))
    }

    /// [`extract`](Self::extract) from a frame whose pixels may be computed on demand (a
    /// [`DisturbedFrame`](crate::vision::disturbed_frame::DisturbedFrame)): the same features,
    /// bit for bit, as from the whole frame.
    pub fn extract_from<P: PixelSource>(
        &mut self,
        image: &mut P,
    ) -> Result<[Blob; 4], VisionError> {
        let windows: Vec<Rect> = match &self.previous {
            Some(previous) => previous.iter().map(|d| d.bbox).collect(),
            None => Vec::new(),
        };
        let (iw, ih) = image.dimensions();
        let margin = self.pipeline.settings.window_margin_px;
        let windows: Vec<Rect> = windows
            .iter()
            .filter(|w| w.x1 <= iw && w.y1 <= ih)
            .map(|w| w.expand(margin, iw, ih))
            .collect();
        let (detections, path) = self.pipeline.run_on(image, &windows);
        self.last_path = path;
        let detections = four(detections)?;
        let target = match (&self.previous, &self.reference) {
            (Some(previous), _) => Some(previous.map(|d| d.blob.centre)),
            (None, Some(reference)) => Some(*reference),
            (None, None) => None,
        };
        let ordered = match target {
            Some(target) => {
                best_assignment(&detections.map(|d| d.blob.centre), &target).map(|i| detections[i])
            }
            None => angle_order(&detections.map(|d| d.blob.centre)).map(|i| detections[i]),
        };
        self.previous = Some(ordered);
        Ok(ordered.map(|d| d.blob))
    }

    /// Forgets the history: the next detection is ordered by [`order_by_angle`](super::order_by_angle).
    pub fn reset(&mut self) {
        self.previous = None;
        self.reference = None;
    }

    /// Forgets the history and matches the next detection to `reference` (e.g. the desired features `s_d`).
    pub fn reset_to(&mut self, reference: [PixelPoint; 4]) {
        self.previous = None;
        self.reference = Some(reference);
    }

    /// The last four features returned, in identity order, if any.
    pub fn previous(&self) -> Option<[Blob; 4]> {
        self.previous.map(|p| p.map(|d| d.blob))
    }
}
