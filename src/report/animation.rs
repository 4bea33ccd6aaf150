//! Animation: frames as a looping GIF, encoded as they come and written atomically at the end.

use std::path::Path;

use image::RgbImage;

use crate::report::atomic::{write_atomic, WriteError};

/// A GIF being encoded in memory (each frame compressed as it is pushed).
pub struct GifWriter {
    encoder: gif::Encoder<Vec<u8>>,
    size: (u16, u16),
    delay: u16,
}

impl GifWriter {
    /// A looping GIF of `width × height` px at `fps`.
    pub fn new(width: u32, height: u32, fps: f64) -> std::io::Result<Self> {
        let size = (
            u16::try_from(width).map_err(std::io::Error::other)?,
            u16::try_from(height).map_err(std::io::Error::other)?,
        );
        let mut encoder =
            gif::Encoder::new(Vec::new(), size.0, size.1, &[]).map_err(std::io::Error::other)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(std::io::Error::other)?;
        Ok(GifWriter {
            encoder,
            size,
            delay: (100.0 / fps).round().clamp(1.0, 65535.0) as u16,
        })
    }

    /// Adds a frame of the GIF's size.
    pub fn push(&mut self, frame: &RgbImage) -> std::io::Result<()> {
        if frame.dimensions() != (u32::from(self.size.0), u32::from(self.size.1)) {
            return Err(std::io::Error::other("a frame of another size"));
        }
        // Speed 20 of NeuQuant's 1–30: good enough colours for grey walls and green dots, fast.
        let mut f = gif::Frame::from_rgb_speed(self.size.0, self.size.1, frame.as_raw(), 20);
        f.delay = self.delay;
        self.encoder.write_frame(&f).map_err(std::io::Error::other)
    }

    /// Writes the GIF to `path`, atomically.
    pub fn finish(self, path: &Path) -> Result<(), WriteError> {
        let bytes = self.encoder.into_inner().map_err(|e| WriteError {
            path: path.to_path_buf(),
            source: std::io::Error::other(e),
        })?;
        write_atomic(path, &bytes)
    }
}

/// Writes `frames` (all the same size) as a looping GIF at `fps`, atomically.
pub fn write_gif(path: &Path, frames: &[RgbImage], fps: f64) -> Result<(), WriteError> {
    let Some(first) = frames.first() else {
        return Ok(());
    };
    let io = |source| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let mut gif = GifWriter::new(first.width(), first.height(), fps).map_err(io)?;
    for f in frames {
        gif.push(f).map_err(io)?;
    }
    gif.finish(path)
}
