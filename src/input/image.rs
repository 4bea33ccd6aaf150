//! Image: a user's image decoded within the byte and pixel budgets, its format read from its bytes.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use image::{ImageReader, Limits, RgbImage};

use super::{read_bytes, InputError, IMAGE_BYTES, MAX_PIXELS};

/// Why an image file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file itself (missing, a device, too large).
    #[error(transparent)]
    Input(#[from] InputError),
    /// Its bytes are not an image floatsim decodes (PNG).
    #[error("'{}' is not a PNG image: {message}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// It has more pixels than floatsim decodes.
    #[error(
        "'{}' is {width}×{height} pixels, more than the {MAX_PIXELS} (4096×4096) floatsim decodes",
        path.display()
    )]
    TooManyPixels {
        /// The file.
        path: PathBuf,
        /// Its width [px].
        width: u32,
        /// Its height [px].
        height: u32,
    },
}

/// Reads an RGB image, whatever its name: the format comes from the file's first bytes, and the
/// header's size is checked before a pixel is decoded (a 500 kB PNG can claim 13000² pixels).
pub fn read_rgb(path: &Path) -> Result<RgbImage, ImageError> {
    let bytes = read_bytes(path, "image", IMAGE_BYTES)?;
    let format = |e: &dyn std::fmt::Display| ImageError::Format {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let reader = || -> Result<ImageReader<Cursor<&[u8]>>, ImageError> {
        let mut r = ImageReader::new(Cursor::new(bytes.as_slice()))
            .with_guessed_format()
            .map_err(|e| format(&e))?;
        let mut limits = Limits::default();
        limits.max_image_width = Some(u32::MAX);
        limits.max_image_height = Some(u32::MAX);
        // The largest decode in budget: 4096² pixels of 16-bit RGBA, plus the decoder's rows.
        limits.max_alloc = Some(MAX_PIXELS * 8 + (64 << 20));
        r.limits(limits);
        Ok(r)
    };
    let (width, height) = reader()?.into_dimensions().map_err(|e| format(&e))?;
    if u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(ImageError::TooManyPixels {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    Ok(reader()?.decode().map_err(|e| format(&e))?.to_rgb8())
}
