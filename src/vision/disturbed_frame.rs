//! DisturbedFrame: a camera frame blurred (optics), then noisy and salted (sensor), computed only
//! where something reads it.
//!
//! A pixel's disturbance is a pure function of the run's seed, the frame's index and the pixel
//! ([`SensorNoise`]). So the feature pipeline's grid scan and crops, the saved frames and a
//! whole-frame pass all see the same bytes, and a frame costs what is read of it. The noise of
//! the scan's grid, which does not depend on what the frame shows, is drawn for the next frame
//! on a spare core ([`NoiseAhead`]) while the physics runs.

use std::ops::Range;
use std::sync::Arc;

use image::RgbImage;

use super::blur::BlurKernel;
use super::noise_ahead::{GridNoise, NoiseAhead, ScanGrid};
use super::pixel_source::{candidates_by_bounds, PixelSource};
use super::sensor_noise::{channels, shifted, SensorNoise};

/// Side of the tiles whose channel ranges bound a blurred pixel [px].
const TILE: u32 = 4;

/// One camera frame under a run's disturbances.
#[derive(Debug)]
pub struct DisturbedFrame {
    clean: RgbImage,
    out: RgbImage,
    index: u64,
    sensor: SensorNoise,
    blur: Option<BlurKernel>,
    /// Per tile, the channel ranges of every pixel the blur of a pixel of the tile reads, as
    /// a [`TileRange`]: one load per sample of the scan.
    ranges: Vec<TileRange>,
    tiles_x: u32,
    /// Horizontal blur sums of the region being prepared.
    sums: Vec<u32>,
    /// A copy of the tile ranges being widened.
    scratch: Vec<u8>,
    /// The sensor's offsets on the scan's grid in frame `scan.index` (current when that is the
    /// loaded frame's).
    scan: Option<GridNoise>,
    /// The sensor's offsets on every pixel of frame `whole.index`, when drawn ahead.
    whole: Option<GridNoise>,
    /// Whether frames are made whole (the report's animation, a controller that reads them):
    /// then the thread draws every pixel's noise ahead, not only the scan's.
    made_whole: bool,
    /// Buffers of offsets to draw into.
    buffers: Vec<Vec<[i16; 4]>>,
    /// The thread that draws the next frame's, started when a core is spare.
    ahead: Option<NoiseAhead>,
}

impl DisturbedFrame {
    /// A frame with Gaussian noise `noise_sigma` [levels], a `salt_pepper` fraction of pixels
    /// black or white, and Gaussian blur `blur` [px], drawn from `seed`.
    pub fn new(seed: u64, noise_sigma: f64, salt_pepper: f64, blur: f64) -> Self {
        DisturbedFrame {
            clean: RgbImage::new(0, 0),
            out: RgbImage::new(0, 0),
            index: 0,
            sensor: SensorNoise::new(seed, noise_sigma, salt_pepper),
            blur: (blur > 0.0).then(|| BlurKernel::new(blur)),
            ranges: Vec::new(),
            tiles_x: 0,
            sums: Vec::new(),
            scratch: Vec::new(),
            scan: None,
            whole: None,
            made_whole: false,
            buffers: Vec::new(),
            ahead: None,
        }
    }

    /// Takes frame number `index`, undisturbed.
    pub fn load(&mut self, image: RgbImage, index: u64) {
        if self.out.dimensions() != image.dimensions() {
            self.out = RgbImage::new(image.width(), image.height());
        }
        // The frame's own buffer: no copy of a whole frame per frame.
        self.clean = image;
        self.index = index;
        if self.blur.is_some() {
            self.bound_tiles();
        }
    }

    /// The whole disturbed frame.
    pub fn full(&mut self) -> &RgbImage {
        let (w, h) = self.clean.dimensions();
        self.made_whole = true;
        self.prepare(0..w, 0..h);
        &self.out
    }

    /// The frame as rendered, before its disturbances.
    pub fn clean(&self) -> &RgbImage {
        &self.clean
    }

    /// The sensor's offsets of pixel `(x, y)`.
    #[inline]
    fn offsets(&self, x: u32, y: u32) -> [i32; 3] {
        let pixel = y * self.clean.width() + x;
        self.sensor.offsets(self.sensor.block(self.index, pixel))
    }

    /// The blurred, undisturbed-by-the-sensor value of pixel `(x, y)`.
    #[inline]
    fn optics(&self, x: u32, y: u32) -> [u8; 3] {
        match &self.blur {
            Some(k) => {
                let (w, h) = self.clean.dimensions();
                k.pixel(self.clean.as_raw(), w, h, x, y)
            }
            None => self.clean.get_pixel(x, y).0,
        }
    }

    /// Bounds of pixel `(x, y)` before the sensor.
    #[inline]
    fn optics_bounds(&self, x: u32, y: u32) -> ([u8; 3], [u8; 3]) {
        match &self.blur {
            // A blurred value is a weighted mean of the pixels within the radius.
            Some(_) => tile_bounds(self.ranges[((y / TILE) * self.tiles_x + x / TILE) as usize]),
            None => {
                let p = self.clean.get_pixel(x, y).0;
                (p, p)
            }
        }
    }

    /// What bounds the blurred (or clean) pixels of row `y`.
    fn row_optics(&self, y: u32) -> RowOptics<'_> {
        let w = self.clean.width() as usize;
        match &self.blur {
            Some(_) => {
                let tx = self.tiles_x as usize;
                let at = (y / TILE) as usize * tx;
                RowOptics::Tiles(&self.ranges[at..at + tx])
            }
            None => RowOptics::Clean(&self.clean.as_raw()[y as usize * w * 3..][..w * 3]),
        }
    }

    /// Lets a buffer of offsets be drawn into again (two are kept).
    fn recycle(&mut self, offsets: Option<Vec<[i16; 4]>>) {
        if let Some(b) = offsets {
            if self.buffers.len() < 2 {
                self.buffers.push(b);
            }
        }
    }

    /// The sensor's offsets of grid row `y` of columns `xs`, if drawn for the loaded frame.
    fn scan_row(&self, y: u32, xs: &[u32]) -> Option<&[[i16; 4]]> {
        let scan = self.scan.as_ref()?;
        if scan.index != self.index || scan.grid.width != self.clean.width() {
            return None;
        }
        scan.row(y, xs)
    }

    /// Per tile, the channel ranges of the clean pixels within the blur's reach of the tile.
    fn bound_tiles(&mut self) {
        let (w, h) = self.clean.dimensions();
        let (tx, ty) = (w.div_ceil(TILE) as usize, h.div_ceil(TILE) as usize);
        self.ranges.clear();
        self.ranges.resize(tx * ty, [0; 8]);
        // On one thread: split in two bands, the pass cost more than it saved (a thread's start
        // and the second core's wake-up cost about what the half saved).
        bound_bands(self.clean.as_raw(), w as usize * 3, tx, &mut self.ranges);
        // Grow each tile's range by the tiles within the blur's radius, along x, then along y:
        // byte minima throughout, as the maxima are kept complemented.
        let reach = self.blur.as_ref().map_or(0, |k| k.radius().div_ceil(TILE)) as usize;
        let bytes = self.ranges.as_flattened_mut();
        for row in bytes.chunks_exact_mut(tx * 8) {
            widen(row, 8, reach, &mut self.scratch);
        }
        widen(bytes, tx * 8, reach, &mut self.scratch);
        self.tiles_x = tx as u32;
    }
}

/// A tile's channel ranges: `r, g, b` minima, then the maxima complemented (`255 − max`, so that
/// widening a range is a byte minimum throughout), then two bytes of padding.
type TileRange = [u8; 8];

/// The `(lo, hi)` of a [`TileRange`].
#[inline(always)]
fn tile_bounds(r: TileRange) -> ([u8; 3], [u8; 3]) {
    ([r[0], r[1], r[2]], [!r[3], !r[4], !r[5]])
}

/// The channel ranges of one row's pixels before the sensor.
enum RowOptics<'a> {
    /// The row's tiles' ranges, of a blurred frame.
    Tiles(&'a [TileRange]),
    /// The row's clean RGB bytes, exact.
    Clean(&'a [u8]),
}

impl RowOptics<'_> {
    /// The range of pixel `x` of the row.
    #[inline(always)]
    fn bounds(&self, x: u32) -> ([u8; 3], [u8; 3]) {
        match self {
            RowOptics::Tiles(t) => tile_bounds(t[(x / TILE) as usize]),
            RowOptics::Clean(row) => {
                let p = &row[x as usize * 3..][..3];
                let p = [p[0], p[1], p[2]];
                (p, p)
            }
        }
    }
}

/// `whole`, if it holds the offsets of every pixel of frame `index`, of size `(w, h)`.
fn current_whole(whole: &Option<GridNoise>, index: u64, (w, h): (u32, u32)) -> Option<&GridNoise> {
    whole
        .as_ref()
        .filter(|n| n.index == index && n.grid.is_whole(w, h))
}

/// Keeps sample `i` with `bounds` if they pass `test`.
#[inline(always)]
fn keep_candidate(
    i: usize,
    (lo, hi): ([u8; 3], [u8; 3]),
    test: &impl Fn([u8; 3], [u8; 3]) -> bool,
    out: &mut Vec<(usize, [u8; 3], [u8; 3])>,
) {
    if test(lo, hi) {
        out.push((i, lo, hi));
    }
}

/// The samples of `xs` whose `bounds`, shifted by their sensor `offsets`, pass `test`, as
/// `(index into xs, lo, hi)` into `out`.
#[inline(always)]
fn keep_shifted(
    xs: &[u32],
    offsets: &[[i16; 4]],
    bounds: impl Fn(u32) -> ([u8; 3], [u8; 3]),
    test: &impl Fn([u8; 3], [u8; 3]) -> bool,
    out: &mut Vec<(usize, [u8; 3], [u8; 3])>,
) {
    for (i, (&x, k)) in xs.iter().zip(offsets).enumerate() {
        let (lo, hi) = bounds(x);
        let k = channels(k);
        keep_candidate(i, (shifted(lo, k), shifted(hi, k)), test, out);
    }
}

/// The channel ranges of the clean pixels of each tile of the bands of `raw` (rows of
/// `row_bytes`, [`TILE`] rows a band, `tx` tiles a band) into `ranges`.
///
/// Written as whole-row byte minima (of the bytes, and of their complements for the maxima),
/// which the compiler vectorises: the pass costs a fraction of what blurring the frame would.
fn bound_bands(raw: &[u8], row_bytes: usize, tx: usize, ranges: &mut [TileRange]) {
    let tile = TILE as usize;
    let (mut lo, mut nhi) = (vec![0u8; row_bytes], vec![0u8; row_bytes]);
    let mut pairs = vec![0u8; row_bytes];
    // Tiles with all their TILE pixels in the row; a short last one is bounded pixel by pixel.
    let whole = (row_bytes / 3 / tile).min(tx);
    let span = tile * 3;
    for (band, tiles) in raw
        .chunks(row_bytes * tile)
        .zip(ranges.chunks_exact_mut(tx))
    {
        // Down the band's rows, byte by byte.
        lo.copy_from_slice(&band[..row_bytes]);
        for (n, &v) in nhi.iter_mut().zip(&band[..row_bytes]) {
            *n = !v;
        }
        for row in band.chunks_exact(row_bytes).skip(1) {
            for ((l, n), &v) in lo.iter_mut().zip(nhi.iter_mut()).zip(row) {
                *l = (*l).min(v);
                *n = (*n).min(!v);
            }
        }
        for (t, range) in tiles.iter_mut().enumerate().skip(whole) {
            let bytes = t * span..((t + 1) * span).min(row_bytes);
            *range = [255; 8];
            for (pl, pn) in lo[bytes.clone()]
                .chunks_exact(3)
                .zip(nhi[bytes].chunks_exact(3))
            {
                for c in 0..3 {
                    range[c] = range[c].min(pl[c]);
                    range[c + 3] = range[c + 3].min(pn[c]);
                }
            }
        }
        // Across the pixels, as whole-row byte operations that vectorise: byte `i` becomes the
        // minimum of channel `i mod 3` over the pixels `i/3 ..= i/3 + 3`, read at each tile's
        // start.
        across(&mut lo, &mut pairs);
        across(&mut nhi, &mut pairs);
        let starts = lo.chunks_exact(span).zip(nhi.chunks_exact(span));
        for (range, (l, n)) in tiles[..whole].iter_mut().zip(starts) {
            *range = [l[0], l[1], l[2], n[0], n[1], n[2], 255, 255];
        }
    }
}

/// `v[i] ← min(v[i], v[i + 3], v[i + 6], v[i + 9])` (one channel over four pixels) wherever
/// all four are in `v`; `pairs` is scratch space of `v`'s length.
fn across(v: &mut [u8], pairs: &mut [u8]) {
    let n = v.len();
    if n < 12 {
        return;
    }
    for ((p, &a), &b) in pairs[..n - 3].iter_mut().zip(&v[..n - 3]).zip(&v[3..]) {
        *p = a.min(b);
    }
    for ((o, &a), &b) in v[..n - 9]
        .iter_mut()
        .zip(&pairs[..n - 9])
        .zip(&pairs[6..n - 3])
    {
        *o = a.min(b);
    }
}

/// `v[i] ← min(v[i − d·stride], …, v[i + d·stride])` for `d ≤ reach`, within `v`; `from` is
/// scratch space.
fn widen(v: &mut [u8], stride: usize, reach: usize, from: &mut Vec<u8>) {
    from.clear();
    from.extend_from_slice(v);
    let from = &from[..];
    for d in 1..=reach {
        let shift = d * stride;
        if shift >= v.len() {
            break;
        }
        let n = v.len() - shift;
        for (a, &b) in v[..n].iter_mut().zip(&from[shift..]) {
            *a = (*a).min(b);
        }
        for (a, &b) in v[shift..].iter_mut().zip(&from[..n]) {
            *a = (*a).min(b);
        }
    }
}

impl PixelSource for DisturbedFrame {
    fn dimensions(&self) -> (u32, u32) {
        self.clean.dimensions()
    }

    fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let base = self.optics(x, y);
        if !self.sensor.is_active() {
            return base;
        }
        shifted(base, self.offsets(x, y))
    }

    fn bounds(&self, x: u32, y: u32) -> ([u8; 3], [u8; 3]) {
        let (lo, hi) = self.optics_bounds(x, y);
        if !self.sensor.is_active() {
            return (lo, hi);
        }
        // Adding an offset and clamping keeps the order of values.
        let k = self.offsets(x, y);
        (shifted(lo, k), shifted(hi, k))
    }

    fn plan_scan(&mut self, xs: &[u32], ys: &[u32]) {
        if !self.sensor.is_active() {
            return;
        }
        let (index, width) = (self.index, self.clean.width());
        // Planned already (the same frame scanned again).
        let current = |s: &GridNoise| s.index == index && s.grid.is(width, xs, ys);
        if self.scan.as_ref().is_some_and(current) {
            return;
        }
        let grid = match &self.scan {
            Some(s) if s.grid.is(width, xs, ys) => s.grid.clone(),
            _ => Arc::new(ScanGrid {
                width,
                xs: xs.to_vec(),
                ys: ys.to_vec(),
            }),
        };
        let old = self.scan.take().map(|s| s.offsets);
        self.recycle(old);
        // This frame's draws: made ahead (on the whole frame when frames are made whole), else
        // now.
        let drawn = match self.ahead.as_mut().map(|a| a.take(index)) {
            Some(Ok(drawn)) => Some(drawn),
            Some(Err(returned)) => {
                self.recycle(returned);
                None
            }
            None => None,
        };
        let into = self.buffers.pop().unwrap_or_default();
        self.scan = Some(match drawn {
            Some(d) if *d.grid == *grid => d,
            Some(d) if d.grid.is_whole(width, self.clean.height()) => {
                let scan = d.gather(grid.clone(), into);
                let old = self.whole.replace(d).map(|w| w.offsets);
                self.recycle(old);
                scan
            }
            other => {
                self.recycle(other.map(|o| o.offsets));
                GridNoise::draw(&self.sensor, index, grid.clone(), into)
            }
        });
        // The next frame's, on a spare core while the physics runs (a dropped frame's are let go).
        if crate::cores::spare() > 0 {
            if self.ahead.is_none() {
                self.ahead = NoiseAhead::start(self.sensor.clone());
            }
            let next = if self.made_whole {
                let (w, h) = self.clean.dimensions();
                match &self.whole {
                    Some(n) if n.grid.is_whole(w, h) => n.grid.clone(),
                    _ => Arc::new(ScanGrid::whole(w, h)),
                }
            } else {
                grid
            };
            let buffer = self.buffers.pop().unwrap_or_default();
            if let Some(ahead) = &mut self.ahead {
                ahead.post(index + 1, next, buffer);
            }
        }
    }

    fn candidates_row(
        &self,
        xs: &[u32],
        y: u32,
        test: impl Fn([u8; 3], [u8; 3]) -> bool,
        out: &mut Vec<(usize, [u8; 3], [u8; 3])>,
    ) {
        if !self.sensor.is_active() {
            let clean = |x, y| self.optics_bounds(x, y);
            return candidates_by_bounds(xs, y, clean, test, out);
        }
        out.clear();
        // The row's tile ranges (or clean pixels) are looked up once, so that the loop over the
        // samples holds only the offsets, their shifts and the test (inlined: what it does not
        // read of the bounds is computed only for the samples kept).
        let optics = self.row_optics(y);
        let Some(offsets) = self.scan_row(y, xs) else {
            // Not planned: drawn here.
            let (mut i, row_start) = (0, y * self.clean.width());
            return self.sensor.each_block(self.index, row_start, xs, |x, d| {
                let (lo, hi) = optics.bounds(x);
                let k = self.sensor.offsets(d);
                keep_candidate(i, (shifted(lo, k), shifted(hi, k)), &test, out);
                i += 1;
            });
        };
        // One loop per kind of row, so that the loop holds no branch on it.
        match optics {
            RowOptics::Tiles(tiles) => {
                let bounds = |x: u32| tile_bounds(tiles[(x / TILE) as usize]);
                keep_shifted(xs, offsets, bounds, &test, out);
            }
            RowOptics::Clean(_) => keep_shifted(xs, offsets, |x| optics.bounds(x), &test, out),
        }
    }

    fn prepare(&mut self, xs: Range<u32>, ys: Range<u32>) {
        let (w, h) = self.clean.dimensions();
        if xs.is_empty() || ys.is_empty() {
            return;
        }
        let cw = (xs.end - xs.start) as usize;
        if let Some(k) = &self.blur {
            // Rows then columns, with the same whole sums as `BlurKernel::pixel`.
            let r = i64::from(k.radius());
            self.sums.clear();
            let row_bytes = w as usize * 3;
            for j in i64::from(ys.start) - r..i64::from(ys.end) + r {
                let y = j.clamp(0, i64::from(h) - 1) as usize;
                let row = &self.clean.as_raw()[y * row_bytes..(y + 1) * row_bytes];
                k.horizontal(row, w, xs.clone(), &mut self.sums);
            }
            let weights = k.weights();
            let out = self.out.as_mut();
            let mut sum = vec![0u32; cw * 3];
            for (dy, y) in ys.clone().enumerate() {
                let row = &mut out[(y as usize * w as usize + xs.start as usize) * 3..][..cw * 3];
                // Row by row of the horizontal sums, over whole rows (loops that vectorise).
                sum.fill(0);
                for (j, &wj) in weights.iter().enumerate() {
                    let h = &self.sums[(dy + j) * cw * 3..][..cw * 3];
                    for (s, &v) in sum.iter_mut().zip(h) {
                        *s += wj * v;
                    }
                }
                for (o, &s) in row.iter_mut().zip(&sum) {
                    *o = BlurKernel::round(s);
                }
            }
        } else {
            for y in ys.clone() {
                let at = (y as usize * w as usize + xs.start as usize) * 3;
                let span = at..at + cw * 3;
                self.out.as_mut()[span.clone()].copy_from_slice(&self.clean.as_raw()[span]);
            }
        }
        if let Some(whole) = current_whole(&self.whole, self.index, self.clean.dimensions()) {
            let out = self.out.as_mut();
            for y in ys {
                let at = y as usize * w as usize + xs.start as usize;
                let row = &mut out[at * 3..][..cw * 3];
                for (px, k) in row.chunks_exact_mut(3).zip(&whole.offsets[at..at + cw]) {
                    let noisy = shifted([px[0], px[1], px[2]], channels(k));
                    px.copy_from_slice(&noisy);
                }
            }
        } else if self.sensor.is_active() {
            let columns: Vec<u32> = xs.clone().collect();
            let out = self.out.as_mut();
            for y in ys {
                let at = (y as usize * w as usize + xs.start as usize) * 3;
                let row = &mut out[at..at + cw * 3];
                self.sensor.each_block(self.index, y * w, &columns, |x, d| {
                    let px = &mut row[(x - xs.start) as usize * 3..][..3];
                    let noisy = shifted([px[0], px[1], px[2]], self.sensor.offsets(d));
                    px.copy_from_slice(&noisy);
                });
            }
        }
    }

    fn image(&self) -> &RgbImage {
        &self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each tile's range is that of its own pixels, on a frame whose last band and last column
    /// of tiles are short.
    #[test]
    fn each_tile_has_the_range_of_its_own_pixels() {
        let (w, h) = (97u32, 155u32);
        let image = RgbImage::from_fn(w, h, |x, y| {
            image::Rgb([(x * 7 + y) as u8, (y * 13) as u8, (x * y) as u8])
        });
        let (tx, ty) = (w.div_ceil(TILE) as usize, h.div_ceil(TILE) as usize);
        let row_bytes = w as usize * 3;
        let mut ranges = vec![[0u8; 8]; tx * ty];
        bound_bands(image.as_raw(), row_bytes, tx, &mut ranges);
        // Channel by channel.
        for (t, (i, j)) in (0..ty)
            .flat_map(|j| (0..tx).map(move |i| (i, j)))
            .enumerate()
        {
            let pixels: Vec<[u8; 3]> = (0..TILE * TILE)
                .map(|p| (i as u32 * TILE + p % TILE, j as u32 * TILE + p / TILE))
                .filter(|&(x, y)| x < w && y < h)
                .map(|(x, y)| image.get_pixel(x, y).0)
                .collect();
            for c in 0..3 {
                let lo = pixels.iter().map(|p| p[c]).min();
                let hi = pixels.iter().map(|p| p[c]).max();
                let (l, h) = tile_bounds(ranges[t]);
                assert_eq!(Some(l[c]), lo, "tile ({i}, {j}), channel {c}");
                assert_eq!(Some(h[c]), hi, "tile ({i}, {j}), channel {c}");
            }
        }
    }

    /// A 53 × 7 frame and the grid its scan plans: every third column, as the scan reads them
    /// (18 samples: two chunks of lanes and a short one), and rows 0, 2, 4 and 6 (the others
    /// drawn as they are read).
    fn scanned_frame() -> (RgbImage, Vec<u32>, Vec<u32>) {
        let image = RgbImage::from_fn(53, 7, |x, y| {
            image::Rgb([(x * 5) as u8, (y * 30 + x) as u8, (200 - x * 3) as u8])
        });
        (
            image,
            (0..53).step_by(3).collect(),
            (0..7).step_by(2).collect(),
        )
    }

    /// The grid scan's rows of candidates, drawn eight pixels at a time (with a short last
    /// chunk), for the planned grid (now, or ahead for the next frame) or not planned, are the
    /// samples whose bounds, each pixel's alone, pass the test, and the bounds hold the pixel.
    #[test]
    fn a_row_of_candidates_drawn_side_by_side_is_each_pixels_bounds() {
        let (image, xs, ys) = scanned_frame();
        for (sigma, salt, blur) in [(10.0, 0.01, 1.0), (10.0, 0.0, 0.0), (0.0, 0.05, 2.0)] {
            let mut frame = DisturbedFrame::new(9, sigma, salt, blur);
            for (index, planned) in [(4, false), (5, true), (6, true), (8, true)] {
                frame.load(image.clone(), index);
                if planned {
                    frame.plan_scan(&xs, &ys);
                }
                candidates_are_each_pixels_bounds(&frame, &xs, sigma);
            }
        }
    }

    /// [`a_row_of_candidates_drawn_side_by_side_is_each_pixels_bounds`] on rows 0 to 6 of `frame`.
    fn candidates_are_each_pixels_bounds(frame: &DisturbedFrame, xs: &[u32], sigma: f64) {
        let mut row = Vec::new();
        for y in 0..7 {
            frame.candidates_row(xs, y, |_, _| true, &mut row);
            assert_eq!(row.len(), xs.len());
            for (i, &(at, lo, hi)) in row.iter().enumerate() {
                let x = xs[i];
                assert_eq!(at, i);
                assert_eq!((lo, hi), frame.bounds(x, y), "σ {sigma}, ({x}, {y})");
                let p = frame.pixel(x, y);
                assert!((0..3).all(|c| lo[c] <= p[c] && p[c] <= hi[c]), "({x}, {y})");
            }
            // A test that keeps some: the same samples as the pixels' own bounds pass.
            let test = |lo: [u8; 3], hi: [u8; 3]| u32::from(hi[1]) + 20 > u32::from(lo[0]);
            frame.candidates_row(xs, y, test, &mut row);
            let want: Vec<(usize, [u8; 3], [u8; 3])> = xs
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    let (lo, hi) = frame.bounds(x, y);
                    (i, lo, hi)
                })
                .filter(|&(_, lo, hi)| test(lo, hi))
                .collect();
            assert_eq!(row, want, "σ {sigma}, row {y}");
        }
    }

    /// Frames made whole, their noise drawn ahead on the whole frame from the second on (a core
    /// spare) or as they are made, hold each pixel drawn alone; their scans' candidates are each
    /// pixel's bounds.
    #[test]
    fn frames_made_whole_hold_each_pixel_drawn_alone() {
        let (image, xs, ys) = scanned_frame();
        for (sigma, salt, blur) in [(10.0, 0.01, 1.0), (25.0, 0.03, 0.0)] {
            let mut frame = DisturbedFrame::new(3, sigma, salt, blur);
            // Frame 3 is dropped: its whole noise, drawn ahead, is let go.
            for index in [0, 1, 2, 4, 5] {
                frame.load(image.clone(), index);
                frame.plan_scan(&xs, &ys);
                candidates_are_each_pixels_bounds(&frame, &xs, sigma);
                let made = frame.full().clone();
                for (x, y, p) in made.enumerate_pixels() {
                    assert_eq!(
                        p.0,
                        frame.pixel(x, y),
                        "σ {sigma}, frame {index}, ({x}, {y})"
                    );
                }
            }
        }
    }

    /// A prepared region, its noise drawn eight pixels at a time, holds each pixel's value drawn
    /// alone.
    #[test]
    fn a_prepared_region_holds_each_pixel_drawn_alone() {
        let image = RgbImage::from_fn(40, 12, |x, y| {
            image::Rgb([(x * 6) as u8, (y * 20 + x) as u8, (250 - x * 5) as u8])
        });
        let cases = [(10.0, 0.01, 1.0), (25.0, 0.03, 0.0), (5.0, 0.0, 2.5)];
        for (sigma, salt, blur) in cases {
            let mut frame = DisturbedFrame::new(5, sigma, salt, blur);
            frame.load(image.clone(), 11);
            // 13 columns (one chunk of lanes and a short one), then regions at the frame's
            // edges, some narrower than the blur's reach of 8 px at σ 2.5.
            for (xs, ys) in [(3..16, 2..9), (0..5, 0..12), (30..40, 6..12), (0..40, 5..6)] {
                frame.prepare(xs.clone(), ys.clone());
                for y in ys {
                    for x in xs.clone() {
                        let want = frame.pixel(x, y);
                        assert_eq!(
                            frame.image().get_pixel(x, y).0,
                            want,
                            "σ {sigma}, blur {blur}, ({x}, {y})"
                        );
                    }
                }
            }
        }
    }
}
