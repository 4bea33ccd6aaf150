//! Captions burnt into snapshots: the time stamp and the viewpoint travel with the image, into
//! a paper or a slide, not only in the page around it.

use image::RgbImage;
use plotters::prelude::*;

/// Height of the caption band [px].
const BAND: u32 = 26;

/// `img` with a white band below it that reads `text`.
pub fn captioned(img: &RgbImage, text: &str) -> RgbImage {
    crate::report::plots::register_font();
    let (w, h) = img.dimensions();
    let mut out = RgbImage::from_pixel(w, h + BAND, image::Rgb([255, 255, 255]));
    image::imageops::replace(&mut out, img, 0, 0);
    {
        let mut raw: Vec<u8> = std::mem::take(&mut out).into_raw();
        {
            let root = BitMapBackend::with_buffer(&mut raw, (w, h + BAND)).into_drawing_area();
            let style = ("sans-serif", 16).into_font().color(&BLACK);
            // A caption that does not fit is cut by the backend, never a failure.
            let _ = root.draw(&Text::new(text.to_string(), (6, h as i32 + 5), style));
            let _ = root.present();
        }
        out = RgbImage::from_raw(w, h + BAND, raw).expect("buffer is w·(h+band)·3");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_caption_band_holds_dark_text_and_keeps_the_image() {
        let img = RgbImage::from_pixel(200, 100, image::Rgb([10, 200, 30]));
        let out = captioned(&img, "t = 1.0 s");
        assert_eq!(out.dimensions(), (200, 126));
        assert!((0..100).all(|y| out.get_pixel(100, y).0 == [10, 200, 30]));
        let dark = (100..126)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| out.get_pixel(x, y).0[0] < 100)
            .count();
        assert!(dark > 20, "the text is drawn: {dark} dark pixels");
    }
}
