//! Captions burnt into snapshots: the time stamp and the viewpoint travel with the image, into
//! a paper or a slide, not only in the page around it. A caption is wrapped to the image's
//! width: the band below the image grows by a line rather than lose the end of the text.

use image::RgbImage;
use plotters::prelude::*;

/// Font size of a caption [px].
const FONT: u32 = 16;
/// Height of one caption line [px].
const LINE: u32 = 21;
/// Room left and right of the text [px].
const MARGIN: u32 = 6;

/// `text` broken into lines no wider than `max_width` as `measure` measures them: at spaces,
/// and inside a word only when the word alone is wider.
pub fn wrap(text: &str, max_width: u32, measure: impl Fn(&str) -> u32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let joined = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if measure(&joined) <= max_width {
            line = joined;
            continue;
        }
        if !line.is_empty() {
            lines.push(std::mem::take(&mut line));
        }
        // A word wider than the line: cut it where it fills one.
        for c in word.chars() {
            let mut longer = line.clone();
            longer.push(c);
            if !line.is_empty() && measure(&longer) > max_width {
                lines.push(std::mem::replace(&mut line, c.to_string()));
            } else {
                line = longer;
            }
        }
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    lines
}

/// `img` with a white band below it that reads `text`, on as many lines as it needs.
pub fn captioned(img: &RgbImage, text: &str) -> RgbImage {
    crate::report::plots::register_font();
    let (w, h) = img.dimensions();
    let font: TextStyle = ("sans-serif", FONT).into_font().into();
    let room = w.saturating_sub(2 * MARGIN);
    let lines = {
        let mut probe = vec![255u8; 3];
        let area = BitMapBackend::with_buffer(&mut probe, (1, 1)).into_drawing_area();
        wrap(text, room, |t| {
            area.estimate_text_size(t, &font)
                .map_or(t.chars().count() as u32 * FONT, |(tw, _)| tw)
        })
    };
    let band = LINE * lines.len() as u32 + 5;
    let mut out = RgbImage::from_pixel(w, h + band, image::Rgb([255, 255, 255]));
    image::imageops::replace(&mut out, img, 0, 0);
    {
        let mut raw: Vec<u8> = std::mem::take(&mut out).into_raw();
        {
            let root = BitMapBackend::with_buffer(&mut raw, (w, h + band)).into_drawing_area();
            let style = font.color(&BLACK);
            for (k, line) in lines.iter().enumerate() {
                // Drawing text cannot fail on a bitmap the size of the image.
                let _ = root.draw(&Text::new(
                    line.clone(),
                    (MARGIN as i32, (h + 5 + LINE * k as u32) as i32),
                    style.clone(),
                ));
            }
            let _ = root.present();
        }
        out = RgbImage::from_raw(w, h + band, raw).expect("buffer is w·(h+band)·3");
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
        assert_eq!(out.dimensions(), (200, 100 + LINE + 5));
        assert!((0..100).all(|y| out.get_pixel(100, y).0 == [10, 200, 30]));
        let dark = (100..out.height())
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| out.get_pixel(x, y).0[0] < 100)
            .count();
        assert!(dark > 20, "the text is drawn: {dark} dark pixels");
    }

    #[test]
    fn wrap_breaks_at_spaces_and_cuts_only_words_wider_than_a_line() {
        let chars = |t: &str| t.chars().count() as u32;
        assert_eq!(wrap("ab cd ef", 5, chars), vec!["ab cd", "ef"]);
        assert_eq!(wrap("abcdefgh", 3, chars), vec!["abc", "def", "gh"]);
        assert_eq!(wrap("", 3, chars), vec![""]);
    }
}
