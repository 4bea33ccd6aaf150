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
/// The excess is computed once per pixel of the region and its one-pixel rim, and each row's medians
/// come from a sorting network over nine shifted rows: minima and maxima of bytes, which vectorise
/// and do not branch on noisy values as sorting each window did.
fn median_excess(image: &RgbImage, region: Rect) -> Vec<u8> {
    let (width, height) = image.dimensions();
    let raw = image.as_raw();
    let (w, h) = (region.width() as usize, region.height() as usize);
    let mut out = Vec::with_capacity(w * h);
    if w == 0 || h == 0 {
        return out;
    }
    // The region and its rim, the rim's pixels replicated from the image border.
    let clamp = |v: i64, n: u32| v.clamp(0, i64::from(n) - 1) as usize;
    let columns: Vec<usize> = (0..w + 2)
        .map(|i| clamp(i64::from(region.x0) + i as i64 - 1, width))
        .collect();
    let mut rim = Vec::with_capacity((w + 2) * (h + 2));
    for j in 0..h + 2 {
        let y = clamp(i64::from(region.y0) + j as i64 - 1, height);
        let row = &raw[y * width as usize * 3..][..width as usize * 3];
        rim.extend(
            columns
                .iter()
                .map(|&x| excess(&row[x * 3..x * 3 + 3]).clamp(0, 255) as u8),
        );
    }
    let mut medians = vec![0u8; w];
    for j in 0..h {
        // Rim rows j, j + 1, j + 2 are the rows above, at and below output row j.
        let window: [&[u8]; 9] =
            std::array::from_fn(|k| &rim[(j + k / 3) * (w + 2) + k % 3..][..w]);
        for (i, m) in medians.iter_mut().enumerate() {
            *m = median9(window.map(|r| r[i]));
        }
        out.extend_from_slice(&medians);
    }
    out
}

/// The median of nine values: Paeth's network of 19 exchanges, which leaves it in the middle.
/// Written out, so that the row loop around it becomes byte minima and maxima of vectors.
#[inline(always)]
fn median9(p: [u8; 9]) -> u8 {
    let [mut p0, mut p1, mut p2, mut p3, mut p4, mut p5, mut p6, mut p7, mut p8] = p;
    macro_rules! exchange {
        ($($a:ident $b:ident),*) => {$(
            let (lo, hi) = ($a.min($b), $a.max($b));
            $a = lo;
            $b = hi;
        )*};
    }
    exchange!(p1 p2, p4 p5, p7 p8, p0 p1, p3 p4, p6 p7, p1 p2, p4 p5, p7 p8, p0 p3);
    exchange!(p5 p8, p4 p7, p3 p6, p1 p4, p2 p5, p4 p7, p4 p2, p6 p4, p4 p2);
    // The last exchanges' other ends are not needed.
    let _ = (p0, p1, p2, p3, p5, p6, p7, p8);
    p4
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The median as the sorted window's middle, pixel by pixel (what `median_excess` was).
    fn sorted_median_excess(image: &RgbImage, region: Rect) -> Vec<u8> {
        let (width, height) = image.dimensions();
        let raw = image.as_raw();
        let at = |x: u32, y: u32| {
            let i = (y as usize * width as usize + x as usize) * 3;
            excess(&raw[i..i + 3]).clamp(0, 255) as u8
        };
        let mut out = Vec::new();
        for y in region.y0..region.y1 {
            let rows = [y.saturating_sub(1), y, (y + 1).min(height - 1)];
            for x in region.x0..region.x1 {
                let cols = [x.saturating_sub(1), x, (x + 1).min(width - 1)];
                let mut window: [u8; 9] = std::array::from_fn(|i| at(cols[i % 3], rows[i / 3]));
                window.sort_unstable();
                out.push(window[4]);
            }
        }
        out
    }

    #[test]
    fn the_network_median_is_the_sorted_windows_middle() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        // Noise, greens and greys, with ties (values from a few levels), on regions at every border.
        let image = RgbImage::from_fn(23, 17, |_, _| {
            let v = next();
            let level = |s: u32| [0u8, 40, 41, 200, 255][((v >> s) % 5) as usize];
            image::Rgb([level(0), level(8), level(16)])
        });
        for (x0, y0, x1, y1) in [
            (0, 0, 23, 17),
            (0, 0, 1, 1),
            (22, 16, 23, 17),
            (3, 2, 20, 9),
            (5, 0, 6, 17),
        ] {
            let region = Rect { x0, y0, x1, y1 };
            assert_eq!(
                median_excess(&image, region),
                sorted_median_excess(&image, region),
                "{region:?}"
            );
        }
        // Every order of nine distinct values keeps the middle one: a sample of permutations.
        for _ in 0..20_000 {
            let mut p: [u8; 9] = std::array::from_fn(|i| 10 * i as u8);
            for i in (1..9).rev() {
                p.swap(i, (next() % (i as u64 + 1)) as usize);
            }
            assert_eq!(median9(p), 40, "{p:?}");
        }
    }
}
