//! Overlay of the paper's Fig. 3: desired features as red circles, detected ones as green marks.

use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_cross_mut, draw_hollow_circle_mut, draw_line_segment_mut};

use crate::vision::pixel::PixelPoint;

const RED: Rgb<u8> = Rgb([230, 20, 20]);
const GREEN: Rgb<u8> = Rgb([20, 255, 60]);

/// Draws `desired` (s_d) as red circles and `detected` (s) as green crosses, joined to their
/// desired partner by a thin line, on a copy of `image`.
pub fn draw_features(
    image: &RgbImage,
    desired: &[PixelPoint; 4],
    detected: Option<&[PixelPoint; 4]>,
) -> RgbImage {
    let mut out = image.clone();
    for d in desired {
        let c = (d.u.round() as i32, d.v.round() as i32);
        for r in [9, 10] {
            draw_hollow_circle_mut(&mut out, c, r, RED);
        }
    }
    if let Some(points) = detected {
        for (p, d) in points.iter().zip(desired) {
            draw_line_segment_mut(
                &mut out,
                (p.u as f32, p.v as f32),
                (d.u as f32, d.v as f32),
                Rgb([255, 255, 255]),
            );
            let c = (p.u.round() as i32, p.v.round() as i32);
            draw_cross_mut(&mut out, GREEN, c.0, c.1);
            draw_hollow_circle_mut(&mut out, c, 4, GREEN);
        }
    }
    out
}
