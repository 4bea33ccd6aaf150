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

use std::f64::consts::PI;

use image::{GrayImage, ImageBuffer, Luma, RgbImage};
use imageproc::distance_transform::Norm;
use imageproc::morphology::{dilate_mut, erode_mut};
use imageproc::region_labelling::{connected_components, Connectivity};
use thiserror::Error;

use super::pixel::PixelPoint;

/// Errors of the vision area.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VisionError {
    /// The image did not contain exactly four green dots that passed the area and roundness filters.
    #[error("features lost: expected 4 green dots, found {found}")]
    FeaturesLost {
        /// Number of accepted blobs.
        found: usize,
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

/// Settings of the green-dot extractor; [`Default`] gives values for 640×480 renders of ~4–5 cm dots at ~2 m.
///
/// A pixel `(r, g, b)` is green when both `g / (r + g + b) ≥ min_chromaticity` and
/// `(g − max(r, b)) / 255 ≥ min_excess_green` hold. Checked by [`FeatureSettings::validate`], which
/// [`FeatureExtractor::new`] and [`extract_full_frame`] call.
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
const MAX_RADIUS_PX: u8 = 50;

/// Above this many candidate regions one full-frame crop is cheaper than many small ones.
const MAX_CROPS: usize = 64;

/// Finds all green blobs in `image` that pass the filters, in raster order of their first pixel.
///
/// For diagnostics (e.g. printing what was seen when features are lost); fails only on invalid `settings`.
pub fn detect_blobs(
    image: &RgbImage,
    settings: &FeatureSettings,
) -> Result<Vec<Blob>, VisionError> {
    let pipeline = Pipeline::new(settings.clone())?;
    let (detections, _) = pipeline.run(image, &[]);
    Ok(detections.into_iter().map(|d| d.blob).collect())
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

/// Tracks the four green dots from frame to frame: same pipeline as [`extract_full_frame`], plus identity.
///
/// The first detection (or the first after [`reset`](Self::reset)) is ordered by [`order_by_angle`], or
/// matched to the points given to [`reset_to`](Self::reset_to). Each later detection is matched to the previous
/// one with [`match_to`], so a dot keeps its index when the pattern rotates or two dots pass each other's
/// angular position. A failed frame keeps the history, so identity survives brief occlusions. The previous
/// detection also gives the search windows; results never depend on them.
#[derive(Debug, Clone)]
pub struct FeatureExtractor {
    pipeline: Pipeline,
    previous: Option<[Detection; 4]>,
    reference: Option<[PixelPoint; 4]>,
    last_path: SearchPath,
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
        let (detections, path) = self.pipeline.run(image, &windows);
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

    /// Forgets the history: the next detection is ordered by [`order_by_angle`].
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

/// Which search produced the last result; only speed differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SearchPath {
    /// Crops around every candidate found by the grid scan.
    FullFrame,
    /// Candidates grouped by the previous detection's windows, which held all of them.
    Tracked,
}

/// An accepted blob and the facts needed to track it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Detection {
    blob: Blob,
    /// Bounding box of the opened component.
    bbox: Rect,
    /// Raster index `y · width + x` of the component's first pixel: a unique, crop-independent sort key.
    first: u64,
}

/// Half-open pixel rectangle `[x0, x1) × [y0, y1)` in image coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

impl Rect {
    fn full(width: u32, height: u32) -> Self {
        Self {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// Grown by `m` on every side, clipped to a `width × height` image.
    fn expand(&self, m: u32, width: u32, height: u32) -> Self {
        Self {
            x0: self.x0.saturating_sub(m),
            y0: self.y0.saturating_sub(m),
            x1: self.x1.saturating_add(m).min(width),
            y1: self.y1.saturating_add(m).min(height),
        }
    }

    fn contains(&self, other: &Rect) -> bool {
        self.x0 <= other.x0 && self.y0 <= other.y0 && other.x1 <= self.x1 && other.y1 <= self.y1
    }

    fn intersects(&self, other: &Rect) -> bool {
        self.x0 < other.x1 && other.x0 < self.x1 && self.y0 < other.y1 && other.y0 < self.y1
    }

    fn union(&self, other: &Rect) -> Self {
        Self {
            x0: self.x0.min(other.x0),
            y0: self.y0.min(other.y0),
            x1: self.x1.max(other.x1),
            y1: self.y1.max(other.y1),
        }
    }

    fn point(x: u32, y: u32) -> Self {
        Self {
            x0: x,
            y0: y,
            x1: x + 1,
            y1: y + 1,
        }
    }
}

/// Merges intersecting rectangles until none intersect, so that no pixel is analysed twice.
fn merge(mut rects: Vec<Rect>) -> Vec<Rect> {
    loop {
        let mut pair = None;
        'search: for i in 0..rects.len() {
            for j in i + 1..rects.len() {
                if rects[i].intersects(&rects[j]) {
                    pair = Some((i, j));
                    break 'search;
                }
            }
        }
        match pair {
            Some((i, j)) => {
                let r = rects.swap_remove(j);
                rects[i] = rects[i].union(&r);
            }
            None => return rects,
        }
    }
}

/// Pixel count, integer moments and bounding box of one labelled component, in image coordinates.
#[derive(Debug, Clone, Copy)]
struct Moments {
    count: u64,
    sx: i64,
    sy: i64,
    sxx: i64,
    syy: i64,
    sxy: i64,
    bbox: Rect,
    first: u64,
}

impl Moments {
    const EMPTY: Moments = Moments {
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

    fn add(&mut self, x: u32, y: u32, width: u32) {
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
    fn roundness(&self) -> f64 {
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

/// Outcome of the exact pipeline on one crop.
enum Analysis {
    /// Every component lies clear of the crop border; these are the accepted ones.
    Done(Vec<Detection>),
    /// A component reaches the unreliable border; analyse this larger crop instead.
    Grow(Rect),
}

/// The validated settings in the integer form the per-pixel tests use.
#[derive(Debug, Clone)]
struct Pipeline {
    settings: FeatureSettings,
    /// `min_chromaticity · 1024`, rounded up, for an integer chromaticity test.
    chroma_q10: u32,
    /// `min_excess_green · 255`, rounded up (≥ 1, so grey never passes).
    excess_min: i32,
    /// Opening radius `k` [px].
    k: u8,
    /// Grid step of the candidate scan, `2k + 1` [px].
    step: u32,
    /// Clearance a component needs from a crop border for its analysis to be exact, `2k + max(ring, 1)` [px].
    margin: u32,
}

impl Pipeline {
    fn new(settings: FeatureSettings) -> Result<Self, VisionError> {
        settings.validate()?;
        let k = settings.opening_radius_px;
        let ring = u32::from(settings.centroid_ring_px);
        Ok(Self {
            chroma_q10: (settings.min_chromaticity * 1024.0).ceil() as u32,
            excess_min: (settings.min_excess_green * 255.0).ceil() as i32,
            k,
            step: 2 * u32::from(k) + 1,
            margin: 2 * u32::from(k) + ring.max(1),
            settings,
        })
    }

    #[inline]
    fn is_green(&self, p: &[u8]) -> bool {
        let (r, g, b) = (u32::from(p[0]), u32::from(p[1]), u32::from(p[2]));
        excess(p) >= self.excess_min && g * 1024 >= self.chroma_q10 * (r + g + b)
    }

    /// All accepted blobs, sorted by their first pixel, and the search that found them.
    ///
    /// `windows` (possibly empty) group the grid candidates if every candidate lies in one; otherwise the
    /// candidates are grouped by labelling the grid. Either way each group gets a crop, so only speed differs.
    fn run(&self, image: &RgbImage, windows: &[Rect]) -> (Vec<Detection>, SearchPath) {
        let (width, height) = image.dimensions();
        if width == 0 || height == 0 {
            return (Vec::new(), SearchPath::FullFrame);
        }
        let xs = grid(width, self.step);
        let ys = grid(height, self.step);
        let hits = self.scan(image, &xs, &ys);
        if !windows.is_empty() {
            // The windows stand in for the grid labelling: each hit joins the first window holding it, and each
            // window's crop is then built around its hits exactly as a cluster's would be.
            let mut boxes: Vec<Option<Rect>> = vec![None; windows.len()];
            let all_held = hits.iter().all(|&(i, j)| {
                let hit = Rect::point(xs[i], ys[j]);
                match windows.iter().position(|w| w.contains(&hit)) {
                    Some(w) => {
                        boxes[w] = Some(boxes[w].map_or(hit, |b| b.union(&hit)));
                        true
                    }
                    None => false,
                }
            });
            if all_held {
                let crops = boxes
                    .iter()
                    .flatten()
                    .map(|b| self.crop_around(b, width, height));
                return (self.detect(image, crops.collect()), SearchPath::Tracked);
            }
        }
        let crops = self.candidate_crops(width, height, &xs, &ys, &hits);
        (self.detect(image, crops), SearchPath::FullFrame)
    }

    /// Grid samples that pass the threshold, as indices into `xs` × `ys`.
    ///
    /// Every component of the opened mask contains a full `(2k+1)²` square of green pixels (clipped by the image
    /// border), and a grid of step `2k+1` that includes the last row and column samples every such square. So
    /// every blob contains a hit, and a crop that keeps all hits where its opening is exact misses no blob.
    fn scan(&self, image: &RgbImage, xs: &[u32], ys: &[u32]) -> Vec<(usize, usize)> {
        let raw = image.as_raw();
        let width = image.width() as usize;
        let mut hits = Vec::new();
        for (j, &y) in ys.iter().enumerate() {
            let row = &raw[y as usize * width * 3..(y as usize + 1) * width * 3];
            for (i, &x) in xs.iter().enumerate() {
                let at = x as usize * 3;
                if self.is_green(&row[at..at + 3]) && self.has_green_runs(image, x, y) {
                    hits.push((i, j));
                }
            }
        }
        hits
    }

    /// Whether the green pixel `(x, y)` lies on a horizontal and a vertical run of `2k+1` green pixels.
    ///
    /// A pixel of the square that makes a blob survive the opening always does (pixels outside the image count
    /// as green, as in imageproc's erosion), so this only discards candidates that cannot be blobs: isolated
    /// green noise, which would otherwise send tracking to the full-frame search.
    fn has_green_runs(&self, image: &RgbImage, x: u32, y: u32) -> bool {
        let reach = 2 * i64::from(self.k);
        let (width, height) = (i64::from(image.width()), i64::from(image.height()));
        let raw = image.as_raw();
        let green = |x: i64, y: i64| {
            if x < 0 || y < 0 || x >= width || y >= height {
                return true;
            }
            let at = ((y * width + x) * 3) as usize;
            self.is_green(&raw[at..at + 3])
        };
        let run = |dx: i64, dy: i64| {
            let side = |sign: i64| {
                (1..=reach)
                    .take_while(|&n| {
                        green(i64::from(x) + sign * n * dx, i64::from(y) + sign * n * dy)
                    })
                    .count() as i64
            };
            side(-1) + side(1) >= reach
        };
        run(1, 0) && run(0, 1)
    }

    /// One crop per 8-connected cluster of grid hits, with room for the blob and the border margin.
    fn candidate_crops(
        &self,
        width: u32,
        height: u32,
        xs: &[u32],
        ys: &[u32],
        hits: &[(usize, usize)],
    ) -> Vec<Rect> {
        if hits.is_empty() {
            return Vec::new();
        }
        // Label only the hits' bounding box on the grid: the whole grid would cost a 0.5 MB union-find per frame.
        let (i0, i1) = hits
            .iter()
            .fold((usize::MAX, 0), |(lo, hi), h| (lo.min(h.0), hi.max(h.0)));
        let (j0, j1) = hits
            .iter()
            .fold((usize::MAX, 0), |(lo, hi), h| (lo.min(h.1), hi.max(h.1)));
        let mut coarse = GrayImage::new((i1 - i0 + 1) as u32, (j1 - j0 + 1) as u32);
        for &(i, j) in hits {
            coarse.put_pixel((i - i0) as u32, (j - j0) as u32, Luma([255]));
        }
        let labels = label(&coarse);
        let mut boxes: Vec<Rect> = Vec::new();
        for &(i, j) in hits {
            let label = labels.get_pixel((i - i0) as u32, (j - j0) as u32)[0] as usize;
            if boxes.len() < label {
                boxes.resize(label, Moments::EMPTY.bbox);
            }
            boxes[label - 1] = boxes[label - 1].union(&Rect::point(xs[i], ys[j]));
        }
        if boxes.len() > MAX_CROPS {
            return vec![Rect::full(width, height)];
        }
        boxes
            .iter()
            .map(|b| self.crop_around(b, width, height))
            .collect()
    }

    /// The crop for a group of hits: their box grown by one grid step (a blob's extent beyond its outermost
    /// hits) plus the border margin, which also puts every hit where the crop's opening is exact.
    fn crop_around(&self, hits: &Rect, width: u32, height: u32) -> Rect {
        hits.expand(self.step + self.margin, width, height)
    }

    /// Runs the exact pipeline on `crops`, growing any crop whose border cuts a component, until all are clean.
    fn detect(&self, image: &RgbImage, crops: Vec<Rect>) -> Vec<Detection> {
        let mut crops = merge(crops);
        'restart: loop {
            let mut found = Vec::new();
            for i in 0..crops.len() {
                match self.analyse(image, crops[i]) {
                    Analysis::Done(detections) => found.extend(detections),
                    Analysis::Grow(bigger) => {
                        // Crops only grow, and a full-frame crop never needs to, so this terminates.
                        crops[i] = bigger;
                        crops = merge(crops);
                        continue 'restart;
                    }
                }
            }
            found.sort_by_key(|d| d.first);
            return found;
        }
    }

    /// The exact pipeline on one crop: threshold, opening, labelling, filters, centroids.
    fn analyse(&self, image: &RgbImage, crop: Rect) -> Analysis {
        let (width, height) = image.dimensions();
        let (cw, ch) = (crop.width() as usize, crop.height() as usize);
        let raw = image.as_raw();
        let mut mask = GrayImage::new(crop.width(), crop.height());
        for (row, dst) in mask.chunks_exact_mut(cw).enumerate() {
            let start = ((crop.y0 as usize + row) * width as usize + crop.x0 as usize) * 3;
            for (d, p) in dst
                .iter_mut()
                .zip(raw[start..start + cw * 3].chunks_exact(3))
            {
                *d = if self.is_green(p) { 255 } else { 0 };
            }
        }
        open(&mut mask, self.k);
        let labels = label(&mask);

        // imageproc numbers components in raster order of their first pixel, so labels are dense from 1.
        let mut moments: Vec<Moments> = Vec::new();
        for (row, line) in labels.chunks_exact(cw).enumerate().take(ch) {
            for (col, &label) in line.iter().enumerate() {
                if label == 0 {
                    continue;
                }
                let label = label as usize;
                if moments.len() < label {
                    moments.resize(label, Moments::EMPTY);
                }
                moments[label - 1].add(crop.x0 + col as u32, crop.y0 + row as u32, width);
            }
        }

        let mut grow: Option<Rect> = None;
        for m in &moments {
            if !crop.contains(&m.bbox.expand(self.margin, width, height)) {
                let wanted = m.bbox.expand(self.margin + self.step, width, height);
                grow = Some(grow.map_or(wanted, |g| g.union(&wanted)));
            }
        }
        if let Some(wanted) = grow {
            return Analysis::Grow(crop.union(&wanted));
        }

        let s = &self.settings;
        let mut detections = Vec::new();
        for (index, m) in moments.iter().enumerate() {
            let area = m.count as f64;
            if area < s.min_area_px || area > s.max_area_px || m.roundness() < s.min_roundness {
                continue;
            }
            let label = index as u32 + 1;
            if let Some(blob) = self.centroid(image, &labels, crop, label, m) {
                detections.push(Detection {
                    blob,
                    bbox: m.bbox,
                    first: m.first,
                });
            }
        }
        Analysis::Done(detections)
    }

    /// Greenness-weighted centroid of component `label` and the pixels within `centroid_ring_px` of it.
    ///
    /// Against grey, the excess green `E = g − max(r, b)` of an anti-aliased pixel is proportional to its green
    /// coverage α, so `w = min(Ẽ / E_ref, 1)`, with `Ẽ` the 3×3 median of E and `E_ref` the component's median
    /// Ẽ, estimates α and the
    /// weighted centroid is that of the disc's area rather than of a binary mask (which quantises and, after
    /// opening, biases). The cap at 1 bounds what a saturated noise pixel can add. Pixels of other components
    /// are skipped, so neighbouring blobs do not pull on each other.
    fn centroid(
        &self,
        image: &RgbImage,
        labels: &ImageBuffer<Luma<u32>, Vec<u32>>,
        crop: Rect,
        label: u32,
        m: &Moments,
    ) -> Option<Blob> {
        let (width, height) = image.dimensions();
        let ring = self.settings.centroid_ring_px;
        let near_box = m.bbox.expand(u32::from(ring), width, height);
        // `near_box` lies inside the crop: `analyse` checked a clearance of `margin ≥ ring`.
        let label_at = |x: u32, y: u32| {
            labels.as_raw()[(y - crop.y0) as usize * crop.width() as usize + (x - crop.x0) as usize]
        };

        // A 3×3 median of E removes isolated salt-and-pepper pixels (a pure-green speck in the rim would weigh
        // as much as a covered pixel) yet keeps the value of a smooth anti-aliased edge.
        let smooth = median_excess(image, near_box);
        let excess_at = |x: u32, y: u32| {
            i32::from(
                smooth[(y - near_box.y0) as usize * near_box.width() as usize
                    + (x - near_box.x0) as usize],
            )
        };

        let mut near = GrayImage::new(near_box.width(), near_box.height());
        let mut greenness = Vec::with_capacity(m.count as usize);
        for y in m.bbox.y0..m.bbox.y1 {
            for x in m.bbox.x0..m.bbox.x1 {
                if label_at(x, y) == label {
                    greenness.push(excess_at(x, y));
                    near.put_pixel(x - near_box.x0, y - near_box.y0, Luma([255]));
                }
            }
        }
        if ring > 0 {
            dilate_mut(&mut near, Norm::LInf, ring);
        }
        let middle = greenness.len() / 2;
        let (_, &mut e_ref, _) = greenness.select_nth_unstable(middle);
        if e_ref <= 0 {
            return None;
        }
        let e_ref = f64::from(e_ref);

        // Sums relative to the bounding box, in raster order, so every crop gives bit-identical results.
        let (mut sw, mut su, mut sv) = (0.0, 0.0, 0.0);
        for y in near_box.y0..near_box.y1 {
            for x in near_box.x0..near_box.x1 {
                if near.get_pixel(x - near_box.x0, y - near_box.y0)[0] == 0 {
                    continue;
                }
                let other = label_at(x, y);
                if other != 0 && other != label {
                    continue;
                }
                let e = excess_at(x, y);
                if e <= 0 {
                    continue;
                }
                let w = (f64::from(e) / e_ref).min(1.0);
                sw += w;
                su += w * (f64::from(x) - f64::from(m.bbox.x0));
                sv += w * (f64::from(y) - f64::from(m.bbox.y0));
            }
        }
        if sw <= 0.0 {
            return None;
        }
        Some(Blob {
            centre: PixelPoint::new(
                f64::from(m.bbox.x0) + su / sw,
                f64::from(m.bbox.y0) + sv / sw,
            ),
            area_px: sw,
        })
    }
}

/// Excess green `g − max(r, b)` of an RGB pixel, in 0–255 units (negative when not green).
#[inline]
fn excess(p: &[u8]) -> i32 {
    i32::from(p[1]) - i32::from(p[0].max(p[2]))
}

/// 3×3 median of the excess green `max(g − max(r, b), 0)` over `region`, row-major, image border replicated.
///
/// Written out rather than imageproc's `median_filter`, whose 256-bin histograms cost ~25 µs per dot here.
fn median_excess(image: &RgbImage, region: Rect) -> Vec<u8> {
    let (width, height) = image.dimensions();
    let raw = image.as_raw();
    let at = |x: u32, y: u32| {
        let i = (y as usize * width as usize + x as usize) * 3;
        excess(&raw[i..i + 3]).clamp(0, 255) as u8
    };
    let mut out = Vec::with_capacity((region.width() * region.height()) as usize);
    for y in region.y0..region.y1 {
        let rows = [y.saturating_sub(1), y, (y + 1).min(height - 1)];
        for x in region.x0..region.x1 {
            let cols = [x.saturating_sub(1), x, (x + 1).min(width - 1)];
            let mut window = [0u8; 9];
            for (i, w) in window.iter_mut().enumerate() {
                *w = at(cols[i % 3], rows[i / 3]);
            }
            window.sort_unstable();
            out.push(window[4]);
        }
    }
    out
}

/// Opening with a `(2k+1)²` square, via imageproc.
///
/// imageproc's distance transform starts every pixel at `min(width + height, 255)`, so on a mask with no
/// background (erosion) or no foreground (dilation) a tiny image would compare that start value with `k`.
/// Both cases have a known answer (unchanged), so they skip the call and every image size behaves alike.
fn open(mask: &mut GrayImage, k: u8) {
    if k == 0 || mask.iter().all(|&p| p == 0) {
        return;
    }
    if mask.contains(&0) {
        erode_mut(mask, Norm::LInf, k);
    }
    if mask.iter().any(|&p| p != 0) {
        dilate_mut(mask, Norm::LInf, k);
    }
}

/// 8-connected components of a binary mask, numbered from 1 in raster order of their first pixel (0 = none).
///
/// imageproc 0.25 indexes past its union-find forest when every pixel opens a new label, which with
/// 8-connectivity happens only for a 1×1 foreground image; that case is answered directly.
fn label(mask: &GrayImage) -> ImageBuffer<Luma<u32>, Vec<u32>> {
    if mask.dimensions() == (1, 1) {
        return ImageBuffer::from_pixel(1, 1, Luma([u32::from(mask.get_pixel(0, 0)[0] != 0)]));
    }
    connected_components(mask, Connectivity::Eight, Luma([0u8]))
}

/// Sample positions `0, step, 2·step, …` plus the last index `len − 1`.
fn grid(len: u32, step: u32) -> Vec<u32> {
    let mut samples: Vec<u32> = (0..len).step_by(step as usize).collect();
    if !(len - 1).is_multiple_of(step) {
        samples.push(len - 1);
    }
    samples
}

/// Exactly four detections, or [`VisionError::FeaturesLost`] with the count.
fn four(detections: Vec<Detection>) -> Result<[Detection; 4], VisionError> {
    let found = detections.len();
    <[Detection; 4]>::try_from(detections).map_err(|_| VisionError::FeaturesLost { found })
}

/// Indices of `points` sorted by `atan2(v − v̄, u − ū) + π` (see [`order_by_angle`]); ties keep input order.
fn angle_order(points: &[PixelPoint; 4]) -> [usize; 4] {
    let (su, sv) = points
        .iter()
        .fold((0.0, 0.0), |(su, sv), p| (su + p.u, sv + p.v));
    let (mu, mv) = (su / 4.0, sv / 4.0);
    let key = points.map(|p| (p.v - mv).atan2(p.u - mu) + PI);
    let mut order = [0, 1, 2, 3];
    order.sort_by(|&a, &b| key[a].total_cmp(&key[b]));
    order
}

/// `order[i]` = index of the point assigned to `reference[i]`, minimising `Σ |points[order[i]] − reference[i]|²`.
fn best_assignment(points: &[PixelPoint; 4], reference: &[PixelPoint; 4]) -> [usize; 4] {
    let mut best = ([0, 1, 2, 3], f64::INFINITY);
    for a in 0..4 {
        for b in (0..4).filter(|&b| b != a) {
            for c in (0..4).filter(|&c| c != a && c != b) {
                let d = 6 - a - b - c;
                let order = [a, b, c, d];
                let cost: f64 = (0..4)
                    .map(|i| points[order[i]].distance_squared(reference[i]))
                    .sum();
                // Strict `<` keeps the first minimum, so ties resolve the same way every time.
                if cost < best.1 {
                    best = (order, cost);
                }
            }
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;
    use imageproc::filter::gaussian_blur_f32;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const W: u32 = 640;
    const H: u32 = 480;

    /// A green dot of the synthetic wall.
    #[derive(Debug, Clone, Copy)]
    struct Dot {
        centre: PixelPoint,
        radius: f64,
    }

    fn dot(u: f64, v: f64, radius: f64) -> Dot {
        Dot {
            centre: PixelPoint::new(u, v),
            radius,
        }
    }

    /// Cabin lighting: 1 at the top-left corner down to 0.6 at the bottom-right.
    fn light(x: u32, y: u32) -> f64 {
        1.0 - 0.25 * f64::from(x) / f64::from(W) - 0.15 * f64::from(y) / f64::from(H)
    }

    fn quantise(value: f64) -> u8 {
        (value * 255.0).round().clamp(0.0, 255.0) as u8
    }

    /// A light grey wall with anti-aliased green discs (16 × 16 supersampling), both under the same light.
    fn render(dots: &[Dot]) -> RgbImage {
        let mut cover = vec![0.0_f64; (W * H) as usize];
        for d in dots {
            let (c, r) = (d.centre, d.radius);
            let lo = |x: f64| (x - r - 1.0).floor().max(0.0) as u32;
            let hi = |x: f64, size: u32| ((x + r + 1.0).ceil().max(0.0) as u32).min(size - 1);
            for y in lo(c.v)..=hi(c.v, H) {
                for x in lo(c.u)..=hi(c.u, W) {
                    let mut inside = 0;
                    for sy in 0..16 {
                        for sx in 0..16 {
                            let pu = f64::from(x) - 0.5 + (f64::from(sx) + 0.5) / 16.0;
                            let pv = f64::from(y) - 0.5 + (f64::from(sy) + 0.5) / 16.0;
                            if (pu - c.u).powi(2) + (pv - c.v).powi(2) <= r * r {
                                inside += 1;
                            }
                        }
                    }
                    let a = &mut cover[(y * W + x) as usize];
                    *a = (*a + f64::from(inside) / 256.0).min(1.0);
                }
            }
        }
        ImageBuffer::from_fn(W, H, |x, y| {
            let (l, a) = (light(x, y), cover[(y * W + x) as usize]);
            let grey = 0.8 * l;
            let mix = |green: f64| quantise(a * green * l + (1.0 - a) * grey);
            Rgb([mix(0.1), mix(0.8), mix(0.1)])
        })
    }

    /// Four dots near the corners of a random rectangle, listed top-left, top-right, bottom-right, bottom-left.
    fn pattern(rng: &mut ChaCha8Rng) -> [Dot; 4] {
        let cu = 320.0 + rng.gen_range(-60.0..60.0);
        let cv = 240.0 + rng.gen_range(-40.0..40.0);
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(su, sv)| {
            dot(
                cu + su * rng.gen_range(70.0..110.0),
                cv + sv * rng.gen_range(50.0..90.0),
                rng.gen_range(6.0..8.0),
            )
        })
    }

    /// `dots` rotated by `angle` [rad] about their mean (clockwise on screen) and then shifted by `(du, dv)`.
    fn moved(dots: &[Dot; 4], angle: f64, du: f64, dv: f64) -> [Dot; 4] {
        let mean = dots
            .iter()
            .map(|d| d.centre)
            .fold((0.0, 0.0), |s, c| (s.0 + c.u / 4.0, s.1 + c.v / 4.0));
        let (sin, cos) = angle.sin_cos();
        dots.map(|d| {
            let (x, y) = (d.centre.u - mean.0, d.centre.v - mean.1);
            dot(
                mean.0 + cos * x - sin * y + du,
                mean.1 + sin * x + cos * y + dv,
                d.radius,
            )
        })
    }

    /// Sets `fraction` of the pixels to white, black or pure green, one third each.
    fn salt_and_pepper(image: &mut RgbImage, fraction: f64, rng: &mut ChaCha8Rng) {
        for p in image.pixels_mut() {
            if rng.gen_bool(fraction) {
                *p = match rng.gen_range(0..3) {
                    0 => Rgb([255, 255, 255]),
                    1 => Rgb([0, 0, 0]),
                    _ => Rgb([0, 255, 0]),
                };
            }
        }
    }

    fn brightness(image: &RgbImage, factor: f64) -> RgbImage {
        let mut out = image.clone();
        for c in out.iter_mut() {
            *c = (f64::from(*c) * factor).round().min(255.0) as u8;
        }
        out
    }

    /// The exact pipeline on one full-frame crop: the ground truth for every faster path.
    fn reference(image: &RgbImage, settings: &FeatureSettings) -> Vec<Detection> {
        let pipeline = Pipeline::new(settings.clone()).expect("valid test settings");
        let (w, h) = image.dimensions();
        if w == 0 || h == 0 {
            return Vec::new();
        }
        pipeline.detect(image, vec![Rect::full(w, h)])
    }

    fn max_error(blobs: &[Blob; 4], dots: &[Dot; 4]) -> f64 {
        blobs
            .iter()
            .zip(dots)
            .map(|(b, d)| b.centre.distance(d.centre))
            .fold(0.0, f64::max)
    }

    fn truth(dots: &[Dot; 4]) -> [PixelPoint; 4] {
        dots.map(|d| d.centre)
    }

    #[test]
    fn finds_centres_within_a_fifth_of_a_pixel_on_clean_frames() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..20 {
            let dots = pattern(&mut rng);
            let blobs =
                extract_full_frame(&render(&dots), &FeatureSettings::default()).expect("four dots");
            let blobs = match_to(blobs, &truth(&dots));
            assert!(max_error(&blobs, &dots) < 0.2, "{blobs:?} vs {dots:?}");
            for (b, d) in blobs.iter().zip(&dots) {
                let area = PI * d.radius * d.radius;
                assert!(
                    (b.area_px - area).abs() < 0.05 * area,
                    "{} vs {area}",
                    b.area_px
                );
            }
        }
    }

    #[test]
    fn finds_centres_within_half_a_pixel_under_noise_blur_and_brightness() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let settings = FeatureSettings::default();
        for case in 0..6 {
            for _ in 0..5 {
                let dots = pattern(&mut rng);
                let mut image = render(&dots);
                match case {
                    0 => salt_and_pepper(&mut image, 0.05, &mut rng),
                    1 => image = gaussian_blur_f32(&image, 1.0),
                    2 => image = brightness(&image, 0.6),
                    3 => image = brightness(&image, 1.3),
                    4 => {
                        salt_and_pepper(&mut image, 0.05, &mut rng);
                        image = brightness(&gaussian_blur_f32(&image, 1.0), 0.6);
                    }
                    _ => {
                        image = brightness(&gaussian_blur_f32(&image, 1.0), 1.3);
                        salt_and_pepper(&mut image, 0.05, &mut rng);
                    }
                }
                let blobs = extract_full_frame(&image, &settings)
                    .unwrap_or_else(|e| panic!("case {case}: {e}"));
                let error = max_error(&match_to(blobs, &truth(&dots)), &dots);
                assert!(error < 0.5, "case {case}: error {error}");
            }
        }
    }

    #[test]
    fn a_fifth_blob_reports_five() {
        let dots = pattern(&mut ChaCha8Rng::seed_from_u64(3));
        let mut all = dots.to_vec();
        all.push(dot(330.0, 245.0, 7.0));
        let error = extract_full_frame(&render(&all), &FeatureSettings::default());
        assert_eq!(error, Err(VisionError::FeaturesLost { found: 5 }));
        assert_eq!(
            error.unwrap_err().to_string(),
            "features lost: expected 4 green dots, found 5"
        );
    }

    #[test]
    fn a_missing_dot_reports_three() {
        let dots = pattern(&mut ChaCha8Rng::seed_from_u64(4));
        let error = extract_full_frame(&render(&dots[..3]), &FeatureSettings::default());
        assert_eq!(error, Err(VisionError::FeaturesLost { found: 3 }));
    }

    #[test]
    fn a_grey_wall_reports_zero() {
        let error = extract_full_frame(&render(&[]), &FeatureSettings::default());
        assert_eq!(error, Err(VisionError::FeaturesLost { found: 0 }));
    }

    #[test]
    fn a_dot_cut_by_the_image_border_is_rejected() {
        let mut dots = pattern(&mut ChaCha8Rng::seed_from_u64(5)).to_vec();
        dots[0] = dot(0.3, 200.0, 7.0);
        let settings = FeatureSettings::default();
        let image = render(&dots);
        assert_eq!(
            extract_full_frame(&image, &settings),
            Err(VisionError::FeaturesLost { found: 3 })
        );
        assert_eq!(
            Pipeline::new(settings.clone())
                .expect("valid")
                .run(&image, &[])
                .0,
            reference(&image, &settings)
        );
    }

    #[test]
    fn the_robot_body_is_not_green() {
        let dots = pattern(&mut ChaCha8Rng::seed_from_u64(6));
        let mut image = render(&dots);
        let body = [
            (Rgb([230, 120, 20]), 20..120, 300..470),
            (Rgb([250, 250, 250]), 150..260, 380..480),
            (Rgb([120, 125, 120]), 500..640, 0..200),
            (Rgb([35, 38, 35]), 560..640, 300..360),
        ];
        for (colour, xs, ys) in body {
            for y in ys {
                for x in xs.clone() {
                    image.put_pixel(x, y, colour);
                }
            }
        }
        let blobs = extract_full_frame(&image, &FeatureSettings::default()).expect("four dots");
        assert!(max_error(&match_to(blobs, &truth(&dots)), &dots) < 0.2);
    }

    #[test]
    fn first_detection_is_ordered_clockwise_from_the_top_left_even_rotated_by_30_degrees() {
        let square = [
            dot(240.0, 160.0, 7.0),
            dot(400.0, 160.0, 7.0),
            dot(400.0, 320.0, 7.0),
            dot(240.0, 320.0, 7.0),
        ];
        for degrees in [0.0_f64, 30.0, -30.0] {
            let dots = moved(&square, degrees.to_radians(), 0.3, -0.2);
            let blobs =
                extract_full_frame(&render(&dots), &FeatureSettings::default()).expect("four dots");
            assert!(max_error(&blobs, &dots) < 0.2, "{degrees}°: {blobs:?}");
        }
    }

    #[test]
    fn tracking_keeps_identity_through_a_rotation_past_45_degrees() {
        let square = [
            dot(240.0, 160.0, 7.0),
            dot(400.0, 160.0, 7.0),
            dot(400.0, 320.0, 7.0),
            dot(240.0, 320.0, 7.0),
        ];
        let mut extractor = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
        for step in 0..=18 {
            let dots = moved(&square, f64::from(step * 5).to_radians(), 0.0, 0.0);
            let blobs = extractor.extract(&render(&dots)).expect("four dots");
            assert!(max_error(&blobs, &dots) < 0.2, "{} degrees", step * 5);
        }
        // Without history the same 90° frame is ordered by angle again, i.e. relabelled.
        extractor.reset();
        let dots = moved(&square, 90.0_f64.to_radians(), 0.0, 0.0);
        let blobs = extractor.extract(&render(&dots)).expect("four dots");
        assert!(blobs[0].centre.distance(dots[3].centre) < 0.2);
    }

    #[test]
    fn tracking_keeps_identity_when_neighbours_pass_each_others_angle() {
        let before = [
            dot(300.0, 140.0, 7.0),
            dot(345.0, 180.0, 7.0),
            dot(420.0, 330.0, 7.0),
            dot(215.0, 320.0, 7.0),
        ];
        let mut after = before;
        after[0].centre.u = 335.0;
        after[1].centre.u = 315.0;
        let settings = FeatureSettings::default();
        let by_angle = extract_full_frame(&render(&after), &settings).expect("four dots");
        assert!(
            by_angle[0].centre.distance(after[1].centre) < 0.2,
            "the scenario must swap the angular order"
        );

        let mut extractor = FeatureExtractor::new(settings).expect("valid");
        let first = extractor.extract(&render(&before)).expect("four dots");
        assert!(max_error(&first, &before) < 0.2);
        let second = extractor.extract(&render(&after)).expect("four dots");
        assert!(max_error(&second, &after) < 0.2, "{second:?}");
    }

    #[test]
    fn reset_to_matches_the_first_detection_to_the_desired_features() {
        let dots = pattern(&mut ChaCha8Rng::seed_from_u64(8));
        let desired = [dots[2], dots[0], dots[3], dots[1]].map(|d| d.centre);
        let mut extractor = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
        extractor.reset_to(desired);
        let blobs = extractor.extract(&render(&dots)).expect("four dots");
        for (b, d) in blobs.iter().zip(&desired) {
            assert!(b.centre.distance(*d) < 0.2);
        }
    }

    #[test]
    fn match_to_ignores_translation_and_scale_of_the_pattern() {
        let reference = [
            PixelPoint::new(0.0, 0.0),
            PixelPoint::new(10.0, 0.0),
            PixelPoint::new(10.0, 10.0),
            PixelPoint::new(0.0, 10.0),
        ];
        // Shifted by far more than the dot spacing, scaled and shuffled.
        let blobs = [3, 1, 0, 2].map(|i: usize| Blob {
            centre: PixelPoint::new(500.0 + 1.5 * reference[i].u, -300.0 + 1.5 * reference[i].v),
            area_px: i as f64,
        });
        let matched = match_to(blobs, &reference);
        assert_eq!(matched.map(|b| b.area_px), [0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn tracked_windows_give_the_full_frame_result_on_a_moving_sequence() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let settings = FeatureSettings::default();
        let base = pattern(&mut rng);
        let mut extractor = FeatureExtractor::new(settings.clone()).expect("valid");
        let mut frame = |angle: f64, du: f64, dv: f64, extractor: &mut FeatureExtractor| {
            let dots = moved(&base, angle, du, dv);
            let mut image = render(&dots);
            // A little green noise everywhere; the opening must remove it in windows and full frame alike.
            for _ in 0..200 {
                let (x, y) = (rng.gen_range(0..W), rng.gen_range(0..H));
                image.put_pixel(x, y, Rgb([0, 255, 0]));
            }
            let blobs = extractor.extract(&image).expect("four dots");
            let mut want: Vec<Blob> = reference(&image, &settings)
                .iter()
                .map(|d| d.blob)
                .collect();
            for b in &blobs {
                let at = want
                    .iter()
                    .position(|w| w == b)
                    .expect("same blob, bit for bit");
                want.swap_remove(at);
            }
            assert!(max_error(&blobs, &dots) < 0.3, "{blobs:?} vs {dots:?}");
        };
        for t in 0..30 {
            let t = f64::from(t);
            frame(0.012 * t, 2.3 * t, -1.1 * t + 0.37, &mut extractor);
            if t > 0.0 {
                assert_eq!(extractor.last_path, SearchPath::Tracked);
            }
        }
        frame(0.35, 69.0 + 150.0, -32.0 + 90.0, &mut extractor);
        assert_eq!(extractor.last_path, SearchPath::FullFrame);
        frame(0.36, 69.0 + 150.5, -32.0 + 90.0, &mut extractor);
        assert_eq!(extractor.last_path, SearchPath::Tracked);
    }

    #[test]
    fn a_lost_frame_keeps_the_identity() {
        let square = [
            dot(240.0, 160.0, 7.0),
            dot(400.0, 160.0, 7.0),
            dot(400.0, 320.0, 7.0),
            dot(240.0, 320.0, 7.0),
        ];
        let mut extractor = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
        extractor.extract(&render(&square)).expect("four dots");
        let turned = moved(&square, 60.0_f64.to_radians(), 0.0, 0.0);
        assert_eq!(
            extractor.extract(&render(&turned[..3])),
            Err(VisionError::FeaturesLost { found: 3 })
        );
        let turned = moved(&square, 20.0_f64.to_radians(), 0.0, 0.0);
        let blobs = extractor.extract(&render(&turned)).expect("four dots");
        assert!(max_error(&blobs, &turned) < 0.2);
    }

    #[test]
    fn empty_and_tiny_images_report_zero() {
        for (w, h) in [(0, 0), (0, 5), (5, 0), (1, 1), (2, 1), (3, 3)] {
            let image = RgbImage::from_pixel(w, h, Rgb([0, 255, 0]));
            let mut extractor = FeatureExtractor::new(FeatureSettings::default()).expect("valid");
            assert_eq!(
                extractor.extract(&image),
                Err(VisionError::FeaturesLost { found: 0 })
            );
        }
    }

    #[test]
    fn default_settings_are_valid() {
        assert_eq!(FeatureSettings::default().validate(), Ok(()));
    }

    #[test]
    fn rejects_negative_min_area() {
        let settings = FeatureSettings {
            min_area_px: -1.0,
            ..FeatureSettings::default()
        };
        let error = FeatureExtractor::new(settings).expect_err("invalid");
        assert_eq!(
            error.to_string(),
            "feature setting `min_area_px` = -1 is invalid; valid: finite and ≥ 0"
        );
    }

    #[test]
    fn rejects_max_area_below_min_area_and_nan_thresholds() {
        let cases = [
            (
                FeatureSettings {
                    max_area_px: 10.0,
                    ..FeatureSettings::default()
                },
                "max_area_px",
            ),
            (
                FeatureSettings {
                    min_chromaticity: f64::NAN,
                    ..FeatureSettings::default()
                },
                "min_chromaticity",
            ),
            (
                FeatureSettings {
                    min_excess_green: 0.0,
                    ..FeatureSettings::default()
                },
                "min_excess_green",
            ),
            (
                FeatureSettings {
                    opening_radius_px: 51,
                    ..FeatureSettings::default()
                },
                "opening_radius_px",
            ),
        ];
        for (settings, name) in cases {
            match settings.validate() {
                Err(VisionError::InvalidSetting { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }

    /// Noise or a flat colour, then random rectangles and discs, half of them in greens.
    fn random_image(w: u32, h: u32, seed: u64) -> RgbImage {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noisy = rng.gen_bool(0.3);
        let flat = Rgb([rng.gen(), rng.gen(), rng.gen()]);
        let mut image = ImageBuffer::from_fn(w, h, |_, _| flat);
        if noisy {
            for p in image.pixels_mut() {
                *p = Rgb([rng.gen(), rng.gen(), rng.gen()]);
            }
        }
        if w == 0 || h == 0 {
            return image;
        }
        for _ in 0..rng.gen_range(0..12) {
            let colour = if rng.gen_bool(0.5) {
                Rgb([
                    rng.gen_range(0..80),
                    rng.gen_range(120..=255),
                    rng.gen_range(0..80),
                ])
            } else {
                Rgb([rng.gen(), rng.gen(), rng.gen()])
            };
            let (cx, cy) = (rng.gen_range(0..w), rng.gen_range(0..h));
            let (rx, ry) = (
                rng.gen_range(0..w.max(2) / 2 + 1),
                rng.gen_range(0..h.max(2) / 2 + 1),
            );
            let disc = rng.gen_bool(0.5);
            for y in cy.saturating_sub(ry)..(cy + ry + 1).min(h) {
                for x in cx.saturating_sub(rx)..(cx + rx + 1).min(w) {
                    let (dx, dy) = (f64::from(x) - f64::from(cx), f64::from(y) - f64::from(cy));
                    if !disc || dx * dx + dy * dy <= f64::from(rx * rx) {
                        image.put_pixel(x, y, colour);
                    }
                }
            }
        }
        image
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        #[test]
        fn random_images_never_panic_and_every_search_matches_the_full_frame_pipeline(
            w in 0u32..120,
            h in 0u32..90,
            seed in any::<u64>(),
            k in 0u8..3,
            ring in 0u8..4,
        ) {
            let image = random_image(w, h, seed);
            let _ = extract_full_frame(&image, &FeatureSettings::default());
            let _ = FeatureExtractor::new(FeatureSettings::default()).expect("valid").extract(&image);

            // Accept everything, so that every component the opening leaves is compared.
            let settings = FeatureSettings {
                opening_radius_px: k,
                centroid_ring_px: ring,
                min_area_px: 0.0,
                min_roundness: 0.0,
                ..FeatureSettings::default()
            };
            let pipeline = Pipeline::new(settings.clone()).expect("valid");
            let want = reference(&image, &settings);
            prop_assert_eq!(&pipeline.run(&image, &[]).0, &want);

            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
            if w > 0 && h > 0 {
                let windows: Vec<Rect> = (0..rng.gen_range(1..5))
                    .map(|_| {
                        let (x0, y0) = (rng.gen_range(0..w), rng.gen_range(0..h));
                        Rect { x0, y0, x1: rng.gen_range(x0 + 1..=w), y1: rng.gen_range(y0 + 1..=h) }
                    })
                    .collect();
                prop_assert_eq!(&pipeline.run(&image, &windows).0, &want);
            }
        }
    }
}
