//! Pipeline: the exact threshold–opening–labelling–filter pipeline, run on crops found by a grid scan.

use image::{GrayImage, ImageBuffer, Luma, RgbImage};
use imageproc::distance_transform::Norm;
use imageproc::morphology::{dilate_mut, erode_mut};
use imageproc::region_labelling::{connected_components, Connectivity};

use super::crop::{merge, Rect};
use super::moments::Moments;
use super::{Blob, FeatureSettings, VisionError};
use crate::vision::pixel_source::{Clean, PixelSource};

/// Above this many candidate regions one full-frame crop is cheaper than many small ones.
const MAX_CROPS: usize = 64;

/// Which search produced the last result; only speed differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum SearchPath {
    /// Crops around every candidate found by the grid scan.
    FullFrame,
    /// Candidates grouped by the previous detection's windows, which held all of them.
    Tracked,
}

/// An accepted blob and the facts needed to track it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Detection {
    pub(super) blob: Blob,
    /// Bounding box of the opened component.
    pub(super) bbox: Rect,
    /// Raster index `y · width + x` of the component's first pixel: a unique, crop-independent sort key.
    pub(super) first: u64,
    /// The pixels its centroid reads (the component and its ring) reach past the image border.
    pub(super) cut: bool,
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
pub(super) struct Pipeline {
    pub(super) settings: FeatureSettings,
    /// `min_chromaticity · 1024`, rounded up, for an integer chromaticity test.
    chroma_q10: u32,
    /// `min_excess_green · 255`, rounded up (≥ 1, so grey never passes).
    excess_min: i32,
    /// Opening radius `k` [px].
    pub(super) k: u8,
    /// Grid step of the candidate scan, `2k + 1` [px].
    step: u32,
    /// Clearance a component needs from a crop border for its analysis to be exact, `2k + max(ring, 1)` [px].
    pub(super) margin: u32,
}

impl Pipeline {
    pub(super) fn new(settings: FeatureSettings) -> Result<Self, VisionError> {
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

    /// Whether a pixel with channels within `lo ..= hi` can pass [`is_green`](Self::is_green):
    /// both tests grow with g and shrink with r and b (the chromaticity one as
    /// `g · (1024 − q) ≥ q · (r + b)`), so the most favourable corner decides.
    #[inline]
    fn may_be_green(&self, lo: [u8; 3], hi: [u8; 3]) -> bool {
        let (r, g, b) = (u32::from(lo[0]), u32::from(hi[1]), u32::from(lo[2]));
        excess(&[lo[0], hi[1], lo[2]]) >= self.excess_min
            && g * (1024 - self.chroma_q10) >= self.chroma_q10 * (r + b)
    }

    /// All accepted blobs, sorted by their first pixel, and the search that found them.
    ///
    /// `windows` (possibly empty) group the grid candidates if every candidate lies in one; otherwise the
    /// candidates are grouped by labelling the grid. Either way each group gets a crop, so only speed differs.
    pub(super) fn run(&self, image: &RgbImage, windows: &[Rect]) -> (Vec<Detection>, SearchPath) {
        self.run_on(&mut Clean(image), windows)
    }

    /// [`run`](Self::run) on a frame whose pixels may be computed on demand.
    pub(super) fn run_on<P: PixelSource>(
        &self,
        image: &mut P,
        windows: &[Rect],
    ) -> (Vec<Detection>, SearchPath) {
        let (width, height) = image.dimensions();
        if width == 0 || height == 0 {
            return (Vec::new(), SearchPath::FullFrame);
        }
        let xs = grid(width, self.step);
        let ys = grid(height, self.step);
        image.plan_scan(&xs, &ys);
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
                return (self.detect_on(image, crops.collect()), SearchPath::Tracked);
            }
        }
        let crops = self.candidate_crops(width, height, &xs, &ys, &hits);
        (self.detect_on(image, crops), SearchPath::FullFrame)
    }

    /// Grid samples that pass the threshold, as indices into `xs` × `ys`.
    ///
    /// Every component of the opened mask contains a full `(2k+1)²` square of green pixels (clipped by the image
    /// border), and a grid of step `2k+1` that includes the last row and column samples every such square. So
    /// every blob contains a hit, and a crop that keeps all hits where its opening is exact misses no blob.
    fn scan<P: PixelSource>(&self, image: &P, xs: &[u32], ys: &[u32]) -> Vec<(usize, usize)> {
        let mut hits = Vec::new();
        let mut row = Vec::new();
        for (j, &y) in ys.iter().enumerate() {
            // Bounds first: a disturbed frame then computes few pixels exactly.
            image.candidates_row(xs, y, |lo, hi| self.may_be_green(lo, hi), &mut row);
            for &(i, lo, hi) in &row {
                let x = xs[i];
                let green = lo == hi || self.is_green(&image.pixel(x, y));
                if green && self.has_green_runs(image, x, y) {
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
    fn has_green_runs<P: PixelSource>(&self, image: &P, x: u32, y: u32) -> bool {
        let reach = 2 * i64::from(self.k);
        let (width, height) = image.dimensions();
        let (width, height) = (i64::from(width), i64::from(height));
        let green = |x: i64, y: i64| {
            if x < 0 || y < 0 || x >= width || y >= height {
                return true;
            }
            let (lo, hi) = image.bounds(x as u32, y as u32);
            self.may_be_green(lo, hi)
                && (lo == hi || self.is_green(&image.pixel(x as u32, y as u32)))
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
    #[cfg(test)]
    pub(super) fn detect(&self, image: &RgbImage, crops: Vec<Rect>) -> Vec<Detection> {
        self.detect_on(&mut Clean(image), crops)
    }

    /// [`detect`](Self::detect) on a frame whose pixels may be computed on demand: each crop is
    /// prepared once before its analysis.
    fn detect_on<P: PixelSource>(&self, image: &mut P, crops: Vec<Rect>) -> Vec<Detection> {
        let mut crops = merge(crops);
        let mut prepared: Vec<Rect> = Vec::new();
        'restart: loop {
            let mut found = Vec::new();
            for i in 0..crops.len() {
                let crop = crops[i];
                if !prepared.iter().any(|p| p.contains(&crop)) {
                    image.prepare(crop.x0..crop.x1, crop.y0..crop.y1);
                    prepared.push(crop);
                }
                match self.analyse(image.image(), crop) {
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
                let ring = u32::from(s.centroid_ring_px).max(1);
                let b = m.bbox;
                detections.push(Detection {
                    blob,
                    bbox: b,
                    first: m.first,
                    cut: b.x0 < ring || b.y0 < ring || b.x1 + ring > width || b.y1 + ring > height,
                });
            }
        }
        Analysis::Done(detections)
    }
}

/// Excess green `g − max(r, b)` of an RGB pixel, in 0–255 units (negative when not green).
#[inline]
pub(super) fn excess(p: &[u8]) -> i32 {
    i32::from(p[1]) - i32::from(p[0].max(p[2]))
}

/// Opening with a `(2k+1)²` square, via imageproc.
///
/// imageproc's distance transform starts every pixel at `min(width + height, 255)`, so on a mask with no
/// background (erosion) or no foreground (dilation) a tiny image would compare that start value with `k`.
/// Both cases have a known answer (unchanged), so they skip the call and every image size behaves alike.
pub(super) fn open(mask: &mut GrayImage, k: u8) {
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
pub(super) fn label(mask: &GrayImage) -> ImageBuffer<Luma<u32>, Vec<u32>> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::disturbed_frame::DisturbedFrame;
    use image::{Rgb, RgbImage};

    /// A scan of a planned grid, its noise drawn now or ahead (frames 1 to 3 on a spare core),
    /// finds the hits of a scan that draws each row as it reads it, on disturbed frames with
    /// green squares scattered over a grey ground.
    #[test]
    fn a_scan_of_a_planned_grid_finds_the_hits_of_an_unplanned_one() {
        let pipeline = Pipeline::new(FeatureSettings::default()).expect("valid");
        let mut image = RgbImage::from_pixel(320, 240, Rgb([120, 124, 118]));
        for s in 0..40u32 {
            let (x0, y0) = ((s * 71) % 300, (s * 37) % 220);
            for y in y0..y0 + 12 {
                for x in x0..x0 + 12 {
                    image.put_pixel(x, y, Rgb([30, 200, 40]));
                }
            }
        }
        let xs = grid(320, pipeline.step);
        let ys = grid(240, pipeline.step);
        for (sigma, salt, blur) in [(10.0, 0.01, 1.0), (25.0, 0.0, 0.0)] {
            let (mut planned, mut unplanned) = (
                DisturbedFrame::new(7, sigma, salt, blur),
                DisturbedFrame::new(7, sigma, salt, blur),
            );
            for index in 0..4 {
                unplanned.load(image.clone(), index);
                let want = pipeline.scan(&unplanned, &xs, &ys);
                assert!(want.len() > 40, "σ {sigma}: {} hits", want.len());
                planned.load(image.clone(), index);
                planned.plan_scan(&xs, &ys);
                let hits = pipeline.scan(&planned, &xs, &ys);
                assert_eq!(hits, want, "σ {sigma}, frame {index}");
            }
        }
    }
}
