//! CameraStage: renders what the robot's camera sees, extracts the four features, reports
//! when they are lost and back, and keeps the frames the report shows.

use image::RgbImage;

use crate::config::goal::Goal;
use crate::control::tasks::visual_servo::FeatureMeasurement;
use crate::mujoco::{CameraId, Data, Frame, MujocoError, OffscreenRenderer, RenderQuality, View};
use crate::report::summary::SummaryBuilder;
use crate::timing::{Stage, StageTimes};
use crate::vision::disturbance::CameraDisturbance;
use crate::vision::disturbed_frame::DisturbedFrame;
use crate::vision::features::{Blob, FeatureExtractor, FeatureSettings, VisionError};
use crate::vision::overlay::draw_features;
use crate::vision::pinhole::CameraModel;
use crate::vision::pixel::PixelPoint;

/// At most this many frames in the animation (a 60 s run at 10 Hz keeps every other one).
const ANIMATION_FRAMES: usize = 600;

/// Where the external views are taken from: an orbit about a point 0.1 m above the CoM.
#[derive(Debug, Clone, Copy)]
pub struct ExternalView {
    /// Azimuth [deg] (MuJoCo's free camera convention).
    pub azimuth: f64,
    /// Elevation [deg], negative looking down.
    pub elevation: f64,
    /// Distance [m]; the cabin is 4 m across.
    pub distance: f64,
}

/// The report's external viewpoint: front-left of the robot, slightly above it.
pub const EXTERNAL_VIEW: ExternalView = ExternalView {
    azimuth: 150.0,
    elevation: -15.0,
    distance: 1.9,
};

impl ExternalView {
    /// How a caption names it.
    pub fn describe(&self) -> String {
        format!(
            "free camera at azimuth {}°, elevation {}°, {} m from the CoM; shadows on",
            self.azimuth,
            self.elevation.to_string().replace('-', "−"),
            self.distance
        )
    }
}

/// A camera frame kept for the report, with what was detected in it.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Simulated time [s].
    pub time: f64,
    /// The image.
    pub image: RgbImage,
    /// Detected features, if any.
    pub detected: Option<[PixelPoint; 4]>,
}

/// The frames a run keeps for its report.
#[derive(Debug, Clone, Default)]
pub struct Frames {
    /// The first camera frame.
    pub first: Option<Snapshot>,
    /// The last camera frame.
    pub last: Option<Snapshot>,
    /// Downscaled camera frames for the animation.
    pub animation: Vec<RgbImage>,
    /// External views at a few instants (time, image).
    pub external: Vec<(f64, RgbImage)>,
}

/// What the camera saw at its last frame.
#[derive(Debug, Clone, Copy)]
pub struct Seen {
    /// The features the controller gets (None while lost).
    pub features: Option<FeatureMeasurement>,
    /// Distance of each feature to its desired position [px] (NaN while lost).
    pub feature_errors_px: [f64; 4],
    /// Mean of those [px] (NaN while lost).
    pub visual_error_px: f64,
    /// Whether the last frame lost the features.
    pub lost: bool,
    /// The detected features [px], in feature order (None while lost).
    pub detected_px: Option<[PixelPoint; 4]>,
}

/// Depth at a pixel of a frame [m] (nearest pixel, clamped to the image).
fn depth_at(frame: &Frame, p: PixelPoint) -> f64 {
    frame.depth_at(p.u.round().max(0.0) as usize, p.v.round().max(0.0) as usize)
}

/// The four dots of a frame, or why they were not found.
type Extracted = Result<[Blob; 4], VisionError>;

/// The camera stage of the loop.
pub struct CameraStage {
    renderer: OffscreenRenderer,
    extractor: FeatureExtractor,
    camera: CameraId,
    intrinsics: CameraModel,
    desired_px: [PixelPoint; 4],
    images: bool,
    disturbance: CameraDisturbance,
    /// The frame under the disturbances, when they change pixels: computed where read.
    disturbed: Option<DisturbedFrame>,
    /// With `disturbed`, the time and detection of the last frame, whose image is made at the end.
    last_disturbed: Option<(f64, Option<[PixelPoint; 4]>)>,
    /// Whether the controller reads the frames: then every disturbed frame is made whole.
    frames_read: bool,
    seen: Seen,
    frames: Frames,
    animation_stride: u64,
    times: StageTimes,
}

impl CameraStage {
    /// Renders `camera` with `intrinsics` at `quality`; keeps images for the report if `images`.
    pub fn new(
        physics: &Data,
        camera: CameraId,
        intrinsics: CameraModel,
        goal: &Goal,
        quality: RenderQuality,
        images: bool,
        disturbance: CameraDisturbance,
    ) -> Result<Self, crate::engine::cosim::RunError> {
        let model = physics.model_arc().clone();
        let (w, h) = (intrinsics.width, intrinsics.height);
        // Only the report's external views cast shadows.
        let renderer = match (images, quality) {
            (false, RenderQuality::Fast) => OffscreenRenderer::without_shadows(model, w, h)?,
            _ => OffscreenRenderer::new(model, w, h, quality)?,
        };
        let mut extractor = FeatureExtractor::new(FeatureSettings::default())?;
        extractor.reset_to(goal.desired_px);
        Ok(CameraStage {
            renderer,
            extractor,
            camera,
            intrinsics,
            desired_px: goal.desired_px,
            images,
            disturbed: disturbance.changes_pixels().then(|| disturbance.frame()),
            last_disturbed: None,
            frames_read: false,
            disturbance,
            seen: Seen {
                features: None,
                feature_errors_px: [f64::NAN; 4],
                visual_error_px: f64::NAN,
                lost: false,
                detected_px: None,
            },
            frames: Frames::default(),
            animation_stride: 2,
            times: StageTimes::default(),
        })
    }

    /// What the last frame showed.
    pub fn seen(&self) -> &Seen {
        &self.seen
    }

    /// The last frame rendered, with what was detected in it.
    pub fn latest(&self) -> Option<&Snapshot> {
        self.frames.last.as_ref()
    }

    /// Makes [`latest`](Self::latest) the last frame at every frame, disturbed as the features
    /// are, for a controller that reads the frames (otherwise a disturbed frame is made whole
    /// only for the report).
    pub fn read_by_controller(&mut self, reads: bool) {
        self.frames_read = reads;
    }

    /// The desired features `s_d` [px].
    pub fn desired_px(&self) -> &[PixelPoint; 4] {
        &self.desired_px
    }

    /// Renders and processes frame number `frame_index` at time `t` of the physics state.
    pub fn frame(
        &mut self,
        physics: &mut Data,
        t: f64,
        frame_index: u64,
        builder: &mut SummaryBuilder,
    ) -> Result<(), crate::engine::cosim::RunError> {
        // A lost frame is never seen: the controller keeps the features it had.
        if self.disturbance.dropped(frame_index) {
            builder.summary.camera_frames_dropped += 1;
            return Ok(());
        }
        let (frame, clean, extracted) = self.render_and_extract(physics, frame_index)?;
        let detected = match extracted {
            Ok(blobs) => Some(self.found(&frame, blobs.map(|b: Blob| b.centre), t, builder)),
            Err(VisionError::FeaturesLost { found, cut }) => {
                self.lost(found, cut, t, builder);
                None
            }
            Err(e) => return Err(e.into()),
        };
        self.keep(clean, t, frame_index, detected);
        Ok(())
    }

    /// Renders the camera's frame and finds the dots in it (under the disturbances, if any);
    /// the undisturbed image too when there are none.
    fn render_and_extract(
        &mut self,
        physics: &mut Data,
        frame_index: u64,
    ) -> Result<(Frame, Option<RgbImage>, Extracted), MujocoError> {
        let (w, h) = (self.intrinsics.width as u32, self.intrinsics.height as u32);
        let started = std::time::Instant::now();
        let mut frame = self
            .renderer
            .render(physics, View::Camera(self.camera), true)?;
        // The image takes the frame's bytes; the frame keeps its depth.
        let rgb = std::mem::take(&mut frame.rgb);
        let image = RgbImage::from_raw(w, h, rgb).expect("frame is w·h·3");
        let rendered = self.times.add(Stage::Render, started);
        let (clean, extracted) = match &mut self.disturbed {
            // Only the pixels the pipeline reads are disturbed; the saved frames in full.
            Some(disturbed) => {
                disturbed.load(image, frame_index);
                (None, self.extractor.extract_from(disturbed))
            }
            None => {
                let extracted = self.extractor.extract(&image);
                (Some(image), extracted)
            }
        };
        self.times.add(Stage::Features, rendered);
        Ok((frame, clean, extracted))
    }

    /// The dots were found at `px`: what the controller gets, and the event if they were lost.
    fn found(
        &mut self,
        frame: &Frame,
        px: [PixelPoint; 4],
        t: f64,
        builder: &mut SummaryBuilder,
    ) -> [PixelPoint; 4] {
        let points = px.map(|p| self.intrinsics.normalize(p));
        let depths = px.map(|p| depth_at(frame, p));
        let errors: [f64; 4] = std::array::from_fn(|i| px[i].distance(self.desired_px[i]));
        let visual_error_px = errors.iter().sum::<f64>() / 4.0;
        builder.visual_error(t, visual_error_px);
        if self.seen.lost {
            builder.event(t, "features back: visual servoing resumes".into());
        }
        self.seen = Seen {
            features: Some(FeatureMeasurement { points, depths }),
            feature_errors_px: errors,
            visual_error_px,
            lost: false,
            detected_px: Some(px),
        };
        px
    }

    /// The dots were lost (`found` blobs in view, `cut` by the border): the event, once.
    fn lost(&mut self, found: usize, cut: usize, t: f64, builder: &mut SummaryBuilder) {
        if !self.seen.lost {
            let cut = match cut {
                0 => String::new(),
                n => format!(" and {n} cut by the border"),
            };
            builder.event(
                t,
                format!("features lost: {found} blobs in view{cut}; VS dropped"),
            );
        }
        self.seen = Seen {
            features: None,
            feature_errors_px: [f64::NAN; 4],
            visual_error_px: f64::NAN,
            lost: true,
            detected_px: None,
        };
    }

    /// Keeps the frame for the report: first, last and animation (`clean` is the undisturbed
    /// image, None when the disturbed one is made on demand).
    fn keep(
        &mut self,
        clean: Option<RgbImage>,
        t: f64,
        frame_index: u64,
        detected: Option<[PixelPoint; 4]>,
    ) {
        let (w, h) = (self.intrinsics.width as u32, self.intrinsics.height as u32);
        let keeps_first = self.frames.first.is_none();
        let animates = self.images && frame_index.is_multiple_of(self.animation_stride);
        let image: RgbImage = match clean {
            Some(image) => image,
            None => {
                self.last_disturbed = Some((t, detected));
                // A disturbed frame is made whole only for who shows it: the report (its first
                // frame and the animation) or a controller that reads the frames.
                match &mut self.disturbed {
                    Some(disturbed)
                        if (keeps_first && self.images) || animates || self.frames_read =>
                    {
                        disturbed.full().clone()
                    }
                    _ => return,
                }
            }
        };
        if keeps_first {
            self.frames.first = Some(Snapshot {
                time: t,
                image: image.clone(),
                detected,
            });
        }
        if animates {
            let animation = &mut self.frames.animation;
            // The animation shows what the controller saw: detected (green) and desired (red).
            let overlaid = draw_features(&image, &self.desired_px, detected.as_ref());
            animation.push(image::imageops::thumbnail(&overlaid, w / 2, h / 2));
            // Bounded memory on long runs: past the cap keep every other frame and halve the
            // frame rate from then on.
            if animation.len() >= ANIMATION_FRAMES {
                let mut k = 0;
                animation.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.animation_stride *= 2;
            }
        }
        // A disturbed last frame is made once, at the end, unless the controller reads each.
        if self.disturbed.is_none() || self.frames_read {
            self.frames.last = Some(Snapshot {
                time: t,
                image,
                detected,
            });
        }
    }

    /// An external view of the robot at time `t`, from the front-left inside the cabin (it is
    /// 4 m across), looking at the CoM `com` [m].
    pub fn external_view(
        &mut self,
        physics: &mut Data,
        t: f64,
        com: [f64; 3],
    ) -> Result<(), MujocoError> {
        let (w, h) = (self.intrinsics.width, self.intrinsics.height);
        let view = View::Orbit {
            lookat: [com[0], com[1], com[2] + 0.1],
            distance: EXTERNAL_VIEW.distance,
            azimuth: EXTERNAL_VIEW.azimuth,
            elevation: EXTERNAL_VIEW.elevation,
        };
        let started = std::time::Instant::now();
        // With shadows: the robot's shadow on the floor, far below its feet, shows that it floats.
        let frame = self.renderer.render_lit(physics, view, false, true)?;
        self.times.add(Stage::Render, started);
        self.frames.external.push((
            t,
            RgbImage::from_raw(w as u32, h as u32, frame.rgb).expect("frame is w·h·3"),
        ));
        Ok(())
    }

    /// How many external views were taken.
    pub fn external_views(&self) -> usize {
        self.frames.external.len()
    }

    /// The frames kept for the report, and the time spent rendering and finding the dots (with
    /// disturbances and without the report's images, no first and last frame).
    pub fn into_frames(mut self) -> (Frames, StageTimes) {
        if let (true, Some(disturbed), Some((time, detected))) =
            (self.images, &mut self.disturbed, self.last_disturbed)
        {
            self.frames.last = Some(Snapshot {
                time,
                image: disturbed.full().clone(),
                detected,
            });
        }
        (self.frames, self.times)
    }
}
