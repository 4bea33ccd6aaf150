//! The greenness-weighted sub-pixel centroid of an accepted blob.

use image::{GrayImage, ImageBuffer, Luma, RgbImage};
use imageproc::distance_transform::Norm;
use imageproc::morphology::dilate_mut;

use super::crop::Rect;
use super::moments::Moments;
use super::pipeline::{excess, Pipeline};
use super::Blob;
use crate::vision::pixel::PixelPoint;

impl Pipeline {
    /// Greenness-weighted centroid of component `label` and the pixels within `centroid_ring_px` of it.
    ///
    /// Against grey, the excess green `E = g − max(r, b)` of an anti-aliased pixel is proportional to its green
    /// coverage α, so `w = min(Ẽ / E_ref, 1)`, with `Ẽ` the 3×3 median of E and `E_ref` the component's median
    /// Ẽ, estimates α and the
    /// weighted centroid is that of the disc's area rather than of a binary mask (which quantises and, after
    /// opening, biases). The cap at 1 bounds what a saturated noise pixel can add. Pixels of other components
    /// are skipped, so neighbouring blobs do not pull on each other.
    pub(super) fn centroid(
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
