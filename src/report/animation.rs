//! Animation: the on-board camera over time as an animated GIF.

use std::path::Path;

use image::RgbImage;

use crate::report::atomic::{write_atomic_with, WriteError};

/// Writes `frames` (all the same size) as a looping GIF at `fps`, atomically.
pub fn write_gif(path: &Path, frames: &[RgbImage], fps: f64) -> Result<(), WriteError> {
    let Some(first) = frames.first() else {
        return Ok(());
    };
    let (w, h) = (first.width() as u16, first.height() as u16);
    let delay = (100.0 / fps).round().max(1.0) as u16;
    write_atomic_with(path, |buf| {
        let mut enc = gif::Encoder::new(buf, w, h, &[]).map_err(std::io::Error::other)?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(std::io::Error::other)?;
        for f in frames {
            // Speed 20 of NeuQuant's 1–30: good enough colours for grey walls and green dots, fast.
            let mut frame = gif::Frame::from_rgb_speed(w, h, f.as_raw(), 20);
            frame.delay = delay;
            enc.write_frame(&frame).map_err(std::io::Error::other)?;
        }
        Ok(())
    })
}
