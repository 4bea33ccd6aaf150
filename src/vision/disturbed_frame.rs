//! DisturbedFrame: a camera frame blurred (optics), then noisy and salted (sensor), computed only
//! where something reads it.
//!
//! A pixel's disturbance is a pure function of the run's seed, the frame's index and the pixel:
//! one Philox4x32-10 block per pixel gives its three channels' Gaussian offsets and its
//! salt-and-pepper draw. So the feature pipeline's grid scan and crops, the saved frames and a
//! whole-frame pass all see the same bytes, and a frame costs what is read of it.

use std::ops::Range;

use image::RgbImage;

use super::blur::BlurKernel;
use super::philox::{philox4x32, philox4x32_words};
use super::pixel_source::{candidates_by_bounds, PixelSource};
use super::rounded_gaussian::RoundedGaussian;

/// Side of the tiles whose channel ranges bound a blurred pixel [px].
const TILE: u32 = 4;

/// Pixels whose Philox blocks are drawn side by side.
const LANES: usize = 8;

/// One camera frame under a run's disturbances.
#[derive(Debug, Clone)]
pub struct DisturbedFrame {
    clean: RgbImage,
    out: RgbImage,
    key: [u32; 2],
    index: u64,
    noise: Option<RoundedGaussian>,
    /// A pixel is salt or pepper when its draw's upper 31 bits are below this (0: never).
    salt_pepper: u32,
    blur: Option<BlurKernel>,
    /// Per channel (`r, g, b` minima, then maxima) and tile, the range of every pixel the blur
    /// of a pixel of the tile reads.
    tiles: [Vec<u8>; 6],
    /// The same ranges tile by tile (`lo`, then `hi`, then two bytes of padding): one load per
    /// sample of the scan.
    ranges: Vec<[u8; 8]>,
    tiles_x: u32,
    /// Horizontal blur sums of the region being prepared.
    sums: Vec<u32>,
    /// A copy of the tile ranges being widened.
    scratch: Vec<u8>,
}

impl DisturbedFrame {
    /// A frame with Gaussian noise `noise_sigma` [levels], a `salt_pepper` fraction of pixels
    /// black or white, and Gaussian blur `blur` [px], drawn from `seed`.
    pub fn new(seed: u64, noise_sigma: f64, salt_pepper: f64, blur: f64) -> Self {
        DisturbedFrame {
            clean: RgbImage::new(0, 0),
            out: RgbImage::new(0, 0),
            key: [seed as u32, (seed >> 32) as u32],
            index: 0,
            noise: (noise_sigma > 0.0).then(|| RoundedGaussian::new(noise_sigma)),
            salt_pepper: (salt_pepper.clamp(0.0, 1.0) * f64::from(1u32 << 31)).round() as u32,
            blur: (blur > 0.0).then(|| BlurKernel::new(blur)),
            tiles: Default::default(),
            ranges: Vec::new(),
            tiles_x: 0,
            sums: Vec::new(),
            scratch: Vec::new(),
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
        self.prepare(0..w, 0..h);
        &self.out
    }

    /// The frame as rendered, before its disturbances.
    pub fn clean(&self) -> &RgbImage {
        &self.clean
    }

    /// The Philox block of pixel `(x, y)`: three channel offsets and a salt-and-pepper draw.
    #[inline]
    fn draws(&self, x: u32, y: u32) -> [u32; 4] {
        let pixel = y * self.clean.width() + x;
        philox4x32(
            [pixel, self.index as u32, (self.index >> 32) as u32, 0],
            self.key,
        )
    }

    /// [`draws`](Self::draws) of the pixels with raster indices `pixels`, side by side, word by
    /// word (`[w][lane]`).
    #[inline(always)]
    fn draws_lanes(&self, pixels: [u32; LANES]) -> [[u32; LANES]; 4] {
        let (lo, hi) = (self.index as u32, (self.index >> 32) as u32);
        philox4x32_words([pixels, [lo; LANES], [hi; LANES], [0; LANES]], self.key)
    }

    /// For each `x` of `xs`, `f(x, block of (x, y))`: the blocks drawn [`LANES`] at a time.
    #[inline(always)]
    fn each_draw(&self, xs: &[u32], y: u32, mut f: impl FnMut(u32, [u32; 4])) {
        let row = y * self.clean.width();
        for chunk in xs.chunks(LANES) {
            // A short last chunk draws for pixel 0 in its empty lanes, and ignores them.
            let mut pixels = [row; LANES];
            for (p, &x) in pixels.iter_mut().zip(chunk) {
                *p += x;
            }
            let d = self.draws_lanes(pixels);
            for (lane, &x) in chunk.iter().enumerate() {
                f(x, d.map(|w| w[lane]));
            }
        }
    }

    /// The salt or pepper that replaces the pixel, if its draw says so.
    #[inline(always)]
    fn salt(&self, draw: u32) -> Option<[u8; 3]> {
        ((draw >> 1) < self.salt_pepper).then(|| if draw & 1 == 1 { [255; 3] } else { [0; 3] })
    }

    /// The three channels' noise offsets of the pixel whose block is `d`.
    #[inline(always)]
    fn offsets(&self, d: [u32; 4]) -> [i32; 3] {
        match &self.noise {
            Some(g) => [g.sample(d[0]), g.sample(d[1]), g.sample(d[2])],
            None => [0; 3],
        }
    }

    /// `base` with the sensor's noise of the pixel whose block is `d`.
    #[inline]
    fn sensor(&self, base: [u8; 3], d: [u32; 4]) -> [u8; 3] {
        match self.salt(d[3]) {
            Some(s) => s,
            None => shifted(base, self.offsets(d)),
        }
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

    /// Bounds of pixel `(x, y)` whose Philox block is `d` (unread without sensor noise).
    #[inline]
    fn bounds_with(&self, x: u32, y: u32, d: [u32; 4]) -> ([u8; 3], [u8; 3]) {
        let (lo, hi) = match &self.blur {
            // A blurred value is a weighted mean of the pixels within the radius.
            Some(_) => {
                let r = self.ranges[((y / TILE) * self.tiles_x + x / TILE) as usize];
                ([r[0], r[1], r[2]], [r[3], r[4], r[5]])
            }
            None => {
                let p = self.clean.get_pixel(x, y).0;
                (p, p)
            }
        };
        if !self.senses() {
            return (lo, hi);
        }
        if let Some(s) = self.salt(d[3]) {
            return (s, s);
        }
        // Adding an offset and clamping keeps the order of values.
        let k = self.offsets(d);
        (shifted(lo, k), shifted(hi, k))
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

    fn senses(&self) -> bool {
        self.noise.is_some() || self.salt_pepper > 0
    }

    /// Per tile, the channel ranges of the clean pixels within the blur's reach of the tile.
    fn bound_tiles(&mut self) {
        let (w, h) = self.clean.dimensions();
        let (tx, ty) = (w.div_ceil(TILE) as usize, h.div_ceil(TILE) as usize);
        let row_bytes = w as usize * 3;
        for b in self.tiles.iter_mut() {
            b.clear();
            b.resize(tx * ty, 0);
        }
        let raw = self.clean.as_raw();
        let [a, b, c, d, e, f] = &mut self.tiles;
        let tiles = [a, b, c, d, e, f].map(|t| &mut t[..]);
        // On one thread: split in two bands, the pass cost more than it saved (a thread's start
        // and the second core's wake-up cost about what the half saved).
        bound_bands(raw, row_bytes, tx, tiles);
        // Grow each tile's range by the tiles within the blur's radius, along x, then along y.
        let reach = self.blur.as_ref().map_or(0, |k| k.radius().div_ceil(TILE)) as usize;
        for (c, b) in self.tiles.iter_mut().enumerate() {
            if c < 3 {
                widen_both(b, tx, reach, u8::min, &mut self.scratch);
            } else {
                widen_both(b, tx, reach, u8::max, &mut self.scratch);
            }
        }
        self.tiles_x = tx as u32;
        let [a, b, c, d, e, f] = &self.tiles;
        self.ranges.clear();
        self.ranges.extend(
            a.iter()
                .zip(b)
                .zip(c)
                .zip(d)
                .zip(e)
                .zip(f)
                .map(|(((((&a, &b), &c), &d), &e), &f)| [a, b, c, d, e, f, 0, 0]),
        );
    }
}

/// The channel ranges of one row's pixels before the sensor.
enum RowOptics<'a> {
    /// The row's tiles' ranges (`r, g, b` minima, then maxima), of a blurred frame.
    Tiles(&'a [[u8; 8]]),
    /// The row's clean RGB bytes, exact.
    Clean(&'a [u8]),
}

impl RowOptics<'_> {
    /// The range of pixel `x` of the row.
    #[inline(always)]
    fn bounds(&self, x: u32) -> ([u8; 3], [u8; 3]) {
        match self {
            RowOptics::Tiles(t) => {
                let r = t[(x / TILE) as usize];
                ([r[0], r[1], r[2]], [r[3], r[4], r[5]])
            }
            RowOptics::Clean(row) => {
                let p = &row[x as usize * 3..][..3];
                let p = [p[0], p[1], p[2]];
                (p, p)
            }
        }
    }
}

/// The channel ranges of the clean pixels of each tile of the bands of `raw` (rows of
/// `row_bytes`, [`TILE`] rows a band, `tx` tiles a band) into `tiles` (`r, g, b` minima, then
/// maxima).
///
/// Written as whole-row minima and maxima of bytes, which the compiler vectorises: the pass
/// costs a fraction of what blurring the frame would.
fn bound_bands(raw: &[u8], row_bytes: usize, tx: usize, mut tiles: [&mut [u8]; 6]) {
    let tile = TILE as usize;
    let (mut lo, mut hi) = (vec![0u8; row_bytes], vec![0u8; row_bytes]);
    let (mut lo2, mut hi2) = (vec![0u8; row_bytes], vec![0u8; row_bytes]);
    // Tiles with all their TILE pixels in the row; a short last one is bounded pixel by pixel.
    let whole = (row_bytes / 3 / tile).min(tx);
    let span = tile * 3;
    for (j, band) in raw.chunks(row_bytes * tile).enumerate() {
        // Down the band's rows, byte by byte.
        lo.copy_from_slice(&band[..row_bytes]);
        hi.copy_from_slice(&band[..row_bytes]);
        for row in band.chunks_exact(row_bytes).skip(1) {
            for ((l, u), &v) in lo.iter_mut().zip(hi.iter_mut()).zip(row) {
                *l = (*l).min(v);
                *u = (*u).max(v);
            }
        }
        let at = j * tx;
        for t in whole..tx {
            let bytes = t * span..((t + 1) * span).min(row_bytes);
            let (mut l, mut u) = ([255u8; 3], [0u8; 3]);
            for (pl, pu) in lo[bytes.clone()]
                .chunks_exact(3)
                .zip(hi[bytes].chunks_exact(3))
            {
                for c in 0..3 {
                    l[c] = l[c].min(pl[c]);
                    u[c] = u[c].max(pu[c]);
                }
            }
            for c in 0..3 {
                tiles[c][at + t] = l[c];
                tiles[c + 3][at + t] = u[c];
            }
        }
        // Across the pixels, as whole-row byte operations that vectorise: byte `i` becomes the
        // range of channel `i mod 3` over the pixels `i/3 ..= i/3 + 3`, read at each tile's start.
        across(&mut lo, &mut lo2, u8::min);
        across(&mut hi, &mut hi2, u8::max);
        for (c, plane) in tiles.iter_mut().enumerate() {
            let (from, channel) = if c < 3 { (&lo, c) } else { (&hi, c - 3) };
            let starts = from.chunks_exact(span).map(|tile| tile[channel]);
            for (t, v) in plane[at..at + whole].iter_mut().zip(starts) {
                *t = v;
            }
        }
    }
}

/// `v[i] ← keep(v[i], v[i + 3], v[i + 6], v[i + 9])` (one channel over four pixels) wherever
/// all four are in `v`; `pairs` is scratch space of `v`'s length.
fn across(v: &mut [u8], pairs: &mut [u8], keep: impl Fn(u8, u8) -> u8 + Copy) {
    let n = v.len();
    if n < 12 {
        return;
    }
    for ((p, &a), &b) in pairs[..n - 3].iter_mut().zip(&v[..n - 3]).zip(&v[3..]) {
        *p = keep(a, b);
    }
    for ((o, &a), &b) in v[..n - 9]
        .iter_mut()
        .zip(&pairs[..n - 9])
        .zip(&pairs[6..n - 3])
    {
        *o = keep(a, b);
    }
}

/// [`widen`] the rows of `tx` tiles of `b`, then its columns.
fn widen_both(
    b: &mut [u8],
    tx: usize,
    reach: usize,
    keep: impl Fn(u8, u8) -> u8 + Copy,
    scratch: &mut Vec<u8>,
) {
    for row in b.chunks_exact_mut(tx) {
        widen(row, 1, reach, keep, scratch);
    }
    widen(b, tx, reach, keep, scratch);
}

/// `p + k` per channel, clamped to 0–255.
#[inline(always)]
fn shifted(p: [u8; 3], k: [i32; 3]) -> [u8; 3] {
    [0, 1, 2].map(|c| (i32::from(p[c]) + k[c]).clamp(0, 255) as u8)
}

/// `v[i] ← keep(v[i − d·stride], …, v[i + d·stride])` for `d ≤ reach`, within `v`; `from` is
/// scratch space.
/// Generic in `keep` so that it inlines and the loops vectorise (a function pointer cost a call
/// per byte).
fn widen(
    v: &mut [u8],
    stride: usize,
    reach: usize,
    keep: impl Fn(u8, u8) -> u8 + Copy,
    from: &mut Vec<u8>,
) {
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
            *a = keep(*a, b);
        }
        for (a, &b) in v[shift..].iter_mut().zip(&from[..n]) {
            *a = keep(*a, b);
        }
    }
}

impl PixelSource for DisturbedFrame {
    fn dimensions(&self) -> (u32, u32) {
        self.clean.dimensions()
    }

    fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let base = self.optics(x, y);
        if !self.senses() {
            return base;
        }
        self.sensor(base, self.draws(x, y))
    }

    fn bounds(&self, x: u32, y: u32) -> ([u8; 3], [u8; 3]) {
        let d = if self.senses() {
            self.draws(x, y)
        } else {
            [0; 4]
        };
        self.bounds_with(x, y, d)
    }

    fn candidates_row(
        &self,
        xs: &[u32],
        y: u32,
        test: impl Fn([u8; 3], [u8; 3]) -> bool,
        out: &mut Vec<(usize, [u8; 3], [u8; 3])>,
    ) {
        if !self.senses() {
            let clean = |x, y| self.bounds_with(x, y, [0; 4]);
            return candidates_by_bounds(xs, y, clean, test, out);
        }
        out.clear();
        // The row's tile ranges (or clean pixels) are looked up once, so that the loop over the
        // samples holds only the draws, their shifts and the test (inlined: what it does not
        // read of the bounds is computed only for the samples kept).
        let optics = self.row_optics(y);
        let mut i = 0;
        self.each_draw(xs, y, |x, d| {
            let (lo, hi) = optics.bounds(x);
            let (lo, hi) = match self.salt(d[3]) {
                Some(s) => (s, s),
                None => {
                    let k = self.offsets(d);
                    (shifted(lo, k), shifted(hi, k))
                }
            };
            if test(lo, hi) {
                out.push((i, lo, hi));
            }
            i += 1;
        });
    }

    fn computed(&self) -> bool {
        self.senses() || self.blur.is_some()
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
            for (dy, y) in ys.clone().enumerate() {
                let row = &mut out[(y as usize * w as usize + xs.start as usize) * 3..][..cw * 3];
                for (dx, px) in row.chunks_exact_mut(3).enumerate() {
                    let mut sum = [0u32; 3];
                    for (j, &wj) in weights.iter().enumerate() {
                        let h = &self.sums[((dy + j) * cw + dx) * 3..][..3];
                        sum[0] += wj * h[0];
                        sum[1] += wj * h[1];
                        sum[2] += wj * h[2];
                    }
                    px.copy_from_slice(&sum.map(BlurKernel::round));
                }
            }
        } else {
            for y in ys.clone() {
                let at = (y as usize * w as usize + xs.start as usize) * 3;
                let span = at..at + cw * 3;
                self.out.as_mut()[span.clone()].copy_from_slice(&self.clean.as_raw()[span]);
            }
        }
        if self.senses() {
            let columns: Vec<u32> = xs.clone().collect();
            let mut out = std::mem::take(&mut self.out);
            for y in ys {
                let at = (y as usize * w as usize + xs.start as usize) * 3;
                let row = &mut out.as_mut()[at..at + cw * 3];
                self.each_draw(&columns, y, |x, d| {
                    let px = &mut row[(x - xs.start) as usize * 3..][..3];
                    let noisy = self.sensor([px[0], px[1], px[2]], d);
                    px.copy_from_slice(&noisy);
                });
            }
            self.out = out;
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
        let mut whole: [Vec<u8>; 6] = std::array::from_fn(|_| vec![0u8; tx * ty]);
        bound_bands(
            image.as_raw(),
            row_bytes,
            tx,
            whole.each_mut().map(|t| &mut t[..]),
        );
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
                assert_eq!(Some(whole[c][t]), lo, "tile ({i}, {j}), channel {c}");
                assert_eq!(Some(whole[c + 3][t]), hi, "tile ({i}, {j}), channel {c}");
            }
        }
    }

    /// The grid scan's rows of candidates, drawn [`LANES`] pixels at a time (with a short last
    /// chunk), are the samples whose bounds, each pixel's alone, pass the test, and the bounds
    /// hold the pixel.
    #[test]
    fn a_row_of_candidates_drawn_side_by_side_is_each_pixels_bounds() {
        let image = RgbImage::from_fn(53, 7, |x, y| {
            image::Rgb([(x * 5) as u8, (y * 30 + x) as u8, (200 - x * 3) as u8])
        });
        for (sigma, salt, blur) in [(10.0, 0.01, 1.0), (10.0, 0.0, 0.0), (0.0, 0.05, 2.0)] {
            let mut frame = DisturbedFrame::new(9, sigma, salt, blur);
            frame.load(image.clone(), 4);
            // Every third column, as the scan reads them: 18 samples, two chunks and a short one.
            let xs: Vec<u32> = (0..53).step_by(3).collect();
            let mut row = Vec::new();
            for y in 0..7 {
                frame.candidates_row(&xs, y, |_, _| true, &mut row);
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
                frame.candidates_row(&xs, y, test, &mut row);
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
    }

    /// A prepared region, its noise drawn [`LANES`] pixels at a time, holds each pixel's value
    /// drawn alone.
    #[test]
    fn a_prepared_region_holds_each_pixel_drawn_alone() {
        let image = RgbImage::from_fn(40, 12, |x, y| {
            image::Rgb([(x * 6) as u8, (y * 20 + x) as u8, (250 - x * 5) as u8])
        });
        for (sigma, salt, blur) in [(10.0, 0.01, 1.0), (25.0, 0.03, 0.0)] {
            let mut frame = DisturbedFrame::new(5, sigma, salt, blur);
            frame.load(image.clone(), 11);
            // 13 columns: one chunk of lanes and a short one.
            frame.prepare(3..16, 2..9);
            for y in 2..9 {
                for x in 3..16 {
                    let want = frame.pixel(x, y);
                    assert_eq!(
                        frame.image().get_pixel(x, y).0,
                        want,
                        "σ {sigma}, ({x}, {y})"
                    );
                }
            }
        }
    }
}
