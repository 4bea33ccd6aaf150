//! PixelSource: what the feature pipeline reads from a camera frame, so that a disturbed frame
//! need only compute the pixels the pipeline looks at.

use std::ops::Range;

use image::RgbImage;

/// A camera frame whose pixels may be computed on demand.
///
/// The feature pipeline reads single pixels (its grid scan) through [`bounds`](Self::bounds) and
/// [`pixel`](Self::pixel), and whole crops through [`prepare`](Self::prepare) then
/// [`image`](Self::image). Every way of reading gives the same values.
pub trait PixelSource {
    /// Width and height [px].
    fn dimensions(&self) -> (u32, u32);

    /// The RGB value of pixel `(x, y)`.
    fn pixel(&self, x: u32, y: u32) -> [u8; 3];

    /// Per-channel bounds `lo ≤ pixel(x, y) ≤ hi`, cheaper than the pixel itself (equal to it
    /// when it is cheap).
    fn bounds(&self, x: u32, y: u32) -> ([u8; 3], [u8; 3]) {
        let p = self.pixel(x, y);
        (p, p)
    }

    /// The samples `(x, y)`, `x` of `xs`, whose [`bounds`](Self::bounds) pass `test`, as
    /// `(index into xs, lo, hi)`, into `out` (cleared first): the grid scan reads a row of
    /// samples at once, which a disturbed frame draws side by side, and keeps the few that may
    /// be green.
    fn candidates_row(
        &self,
        xs: &[u32],
        y: u32,
        test: impl Fn([u8; 3], [u8; 3]) -> bool,
        out: &mut Vec<(usize, [u8; 3], [u8; 3])>,
    ) {
        candidates_by_bounds(xs, y, |x, y| self.bounds(x, y), test, out);
    }

    /// The grid `xs × ys` the scan is about to read through
    /// [`candidates_row`](Self::candidates_row): a disturbed frame draws its noise there at once,
    /// or has it drawn already.
    fn plan_scan(&mut self, _xs: &[u32], _ys: &[u32]) {}

    /// Makes the pixels of `xs × ys` readable through [`image`](Self::image).
    fn prepare(&mut self, xs: Range<u32>, ys: Range<u32>);

    /// The frame, exact at least on every region [`prepare`](Self::prepare)d since it was loaded.
    fn image(&self) -> &RgbImage;
}

/// An undisturbed frame: every pixel is already there.
pub struct Clean<'a>(pub &'a RgbImage);

impl PixelSource for Clean<'_> {
    fn dimensions(&self) -> (u32, u32) {
        self.0.dimensions()
    }

    #[inline]
    fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        self.0.get_pixel(x, y).0
    }

    fn prepare(&mut self, _xs: Range<u32>, _ys: Range<u32>) {}

    fn image(&self) -> &RgbImage {
        self.0
    }
}

/// The samples `(x, y)`, `x` of `xs`, whose `bounds` pass `test`, as `(index into xs, lo, hi)`,
/// into `out` (cleared first): [`PixelSource::candidates_row`] one sample at a time.
pub(crate) fn candidates_by_bounds(
    xs: &[u32],
    y: u32,
    bounds: impl Fn(u32, u32) -> ([u8; 3], [u8; 3]),
    test: impl Fn([u8; 3], [u8; 3]) -> bool,
    out: &mut Vec<(usize, [u8; 3], [u8; 3])>,
) {
    out.clear();
    for (i, &x) in xs.iter().enumerate() {
        let (lo, hi) = bounds(x, y);
        if test(lo, hi) {
            out.push((i, lo, hi));
        }
    }
}
