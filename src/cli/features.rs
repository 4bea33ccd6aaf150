//! `floatsim features`: the four green dots of an image, in pixels.

use std::path::PathBuf;

use anyhow::Result;

use floatsim::vision::features::{extract_full_frame, FeatureSettings, VisionError};

use super::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The image (PNG).
    image: PathBuf,
    /// Print JSON `{"points": [{"u", "v", "area_px"}, ...]}`.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let path = &a.image;
    let img = match floatsim::input::image::read_rgb(path) {
        Ok(i) => i,
        Err(e) => {
            super::warnln!("floatsim: error: {e}");
            return Err(ExitCode(2).into());
        }
    };
    match extract_full_frame(&img, &FeatureSettings::default()) {
        Ok(blobs) => {
            if a.json {
                let points: Vec<_> = blobs
                    .iter()
                    .map(|b| serde_json::json!({"u": b.centre.u, "v": b.centre.v, "area_px": b.area_px}))
                    .collect();
                super::outln!(
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({ "points": points }))?
                );
            } else {
                for (i, b) in blobs.iter().enumerate() {
                    super::outln!(
                        "{i}: u = {:.3} px, v = {:.3} px, area {:.1} px²",
                        b.centre.u,
                        b.centre.v,
                        b.area_px
                    );
                }
            }
            Ok(())
        }
        Err(VisionError::FeaturesLost { found, cut }) => {
            let cut = match cut {
                0 => String::new(),
                1 => " and 1 cut by the image border (a cut dot's centre is biased)".into(),
                n => format!(" and {n} cut by the image border (a cut dot's centre is biased)"),
            };
            super::warnln!(
                "floatsim: features lost: found {found} green blobs{cut} in '{}', need exactly 4",
                path.display()
            );
            Err(ExitCode(3).into())
        }
        Err(e) => Err(e.into()),
    }
}
