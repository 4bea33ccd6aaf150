//! PNG output of rendered frames: RGB, and depth as 16-bit millimetres.

use std::path::Path;

use image::{ImageBuffer, ImageEncoder, Luma, RgbImage};

use crate::mujoco::Frame;
use crate::report::atomic::{write_atomic_with, WriteError};

/// The RGB part of a frame as an image.
pub fn frame_rgb(frame: &Frame) -> RgbImage {
    RgbImage::from_raw(frame.width as u32, frame.height as u32, frame.rgb.clone())
        .expect("frame buffer has width·height·3 bytes")
}

/// Writes an RGB image as PNG, atomically.
pub fn write_png(path: &Path, img: &RgbImage) -> Result<(), WriteError> {
    write_atomic_with(path, |buf| {
        image::codecs::png::PngEncoder::new(buf)
            .write_image(
                img.as_raw(),
                img.width(),
                img.height(),
                image::ExtendedColorType::Rgb8,
            )
            .map_err(std::io::Error::other)
    })
}

/// Writes metric depth as a 16-bit grayscale PNG in **millimetres** (1 unit = 1 mm, so
/// 0–65.535 m; farther is clipped to 65535), atomically.
pub fn write_depth_png(path: &Path, frame: &Frame) -> Result<(), WriteError> {
    let mm: Vec<u16> = frame
        .depth_metric()
        .iter()
        .map(|&d| (d as f64 * 1000.0).round().clamp(0.0, 65535.0) as u16)
        .collect();
    let img: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_raw(frame.width as u32, frame.height as u32, mm)
            .expect("depth has width·height entries");
    write_atomic_with(path, |buf| {
        image::DynamicImage::ImageLuma16(img)
            .write_to(&mut std::io::Cursor::new(buf), image::ImageFormat::Png)
            .map_err(std::io::Error::other)
    })
}
