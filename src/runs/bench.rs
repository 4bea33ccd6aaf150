//! Benchmarks of the pieces of a run (`floatsim bench`, `cargo bench`): one workload per name.

pub mod lockstep;
pub mod ratios;
pub mod robot;

use std::time::Instant;

use image::RgbImage;
use serde::Serialize;

use crate::config::scenario::Scenario;
use crate::config::setup::{Setup, SetupError};
use crate::control::context::Observation;
use crate::control::qp::{QpOptions, QpProblem};
use crate::control::tasks::visual_servo::FeatureMeasurement;
use crate::mujoco::{Data, ObjectId, OffscreenRenderer, RenderQuality, View};
use crate::report::run_dir::RunDir;
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::configuration::{Axes, Configuration, FrameRef};
use crate::runs::experiment::{run_experiment, ExperimentError};
use crate::timing::TickStats;
use crate::vision::disturbed_frame::DisturbedFrame;
use crate::vision::features::{FeatureExtractor, FeatureSettings};
use crate::vision::pinhole::IMAGE_SIZE;

/// Everything the benchmarks time, set up once on the default `S_VS-P-CMC` experiment at t = 0.
pub struct Workloads {
    setup: Setup,
    /// The same experiment with `SCA` in its stack (`(VS / P) << (CMC + JOINTS + SCA)`).
    with_sca: Setup,
    observation: Observation,
    cfg: Configuration,
    cmm: CentroidalMomentum,
    a: nalgebra::DMatrix<f64>,
    level0: QpProblem,
    renderer: OffscreenRenderer,
    frame: RgbImage,
    extractor: FeatureExtractor,
    /// The frame under the disturbances of [`ratios::disturbed`], and its own tracker.
    disturbed: DisturbedFrame,
    disturbed_extractor: FeatureExtractor,
    disturbed_frames: u64,
    physics: Data,
}

impl Workloads {
    /// Builds the default experiment, renders a frame, records the first tick's level-0 QP.
    pub fn new() -> Result<Self, SetupError> {
        let mut setup = Setup::new(Scenario::default())?;
        let with_sca = Setup::new(Scenario {
            stack: SCA_STACK.into(),
            ..Scenario::default()
        })?;
        let g = &setup.goal;
        let points = g.dots_world.map(|d| {
            setup
                .camera
                .project(&g.world_from_optical_initial, &d)
                .expect("the pattern is in view at t = 0")
        });
        let observation = Observation {
            features: Some(FeatureMeasurement {
                points: points.map(|p| p.0),
                depths: points.map(|p| p.1),
            }),
            ..Default::default()
        };
        let level0 = setup
            .controller
            .level_problems(&observation)
            .map_err(SetupError::Control)?
            .remove(0);
        let model = setup.physics_model.clone();
        let (w, h) = IMAGE_SIZE;
        let mut renderer = OffscreenRenderer::new(model.clone(), w, h, RenderQuality::Fast)?;
        let mut physics = setup.physics.clone();
        let f = renderer.render(&mut physics, View::Camera(setup.robot.camera), true)?;
        let frame = RgbImage::from_raw(w as u32, h as u32, f.rgb).expect("w·h·3");
        let mut extractor =
            FeatureExtractor::new(FeatureSettings::default()).expect("default settings are valid");
        extractor.reset_to(setup.goal.desired_px);
        let disturbed_extractor = extractor.clone();
        let disturbed = ratios::disturbed(Scenario::default())
            .camera_disturbance()
            .frame();
        // A random-looking but fixed state for the kinematic workloads.
        let mut q = setup.robot.initial_qpos();
        for (i, hinge) in setup.robot.hinges.iter().enumerate() {
            let t = ((i * 7919) % 101) as f64 / 100.0;
            let (lo, hi) = hinge.span();
            q[hinge.qpos] = lo + t * (hi - lo);
        }
        let cfg = Configuration::new(model.clone(), &q)?;
        let cmm = CentroidalMomentum::new(setup.robot.base);
        Ok(Workloads {
            a: nalgebra::DMatrix::zeros(6, model.nv()),
            observation,
            cfg,
            cmm,
            level0,
            renderer,
            frame,
            extractor,
            disturbed,
            disturbed_extractor,
            disturbed_frames: 0,
            physics,
            setup,
            with_sca,
        })
    }

    /// `cmm`: A(q) at a fixed state (kinematics done).
    pub fn cmm(&mut self) {
        self.cmm.compute_into(&self.cfg, &mut self.a);
    }

    /// `jacobians`: the camera body's local Jacobian and the CoM Jacobian.
    pub fn jacobians(&mut self) -> f64 {
        let j = self
            .cfg
            .jacobian(FrameRef::Body(self.setup.robot.torso), Axes::Local)
            .expect("valid body");
        self.cmm.compute_into(&self.cfg, &mut self.a);
        let mass = self.cfg.mass(self.setup.robot.base);
        j[(0, 0)] + self.a[(0, 0)] / mass
    }

    /// `qp_level`: level 0 of S_VS-P-CMC (VS under CMC + JOINTS) at the first tick.
    pub fn qp_level(&self) -> f64 {
        self.level0
            .solve(&QpOptions::default())
            .map(|s| s.x[0])
            .unwrap_or(f64::NAN)
    }

    /// `qp_level` forced through clarabel (to compare with the fast path).
    pub fn qp_level_clarabel(&self) -> f64 {
        self.level0
            .solve(&QpOptions {
                fast_path: false,
                ..QpOptions::default()
            })
            .map(|s| s.x[0])
            .unwrap_or(f64::NAN)
    }

    /// `control_tick`: one controller tick (tasks, A, J_s, both levels, integration).
    pub fn control_tick(&mut self) -> f64 {
        self.setup
            .controller
            .step(&self.observation)
            .map(|c| c.qdot[0])
            .unwrap_or(f64::NAN)
    }

    /// `sca`: one controller tick of the default stack with `SCA` (the same first ticks as
    /// `control_tick`): its median minus `control_tick`'s is what `SCA` costs.
    pub fn sca_tick(&mut self) -> f64 {
        self.with_sca
            .controller
            .step(&self.observation)
            .map(|c| c.qdot[0])
            .unwrap_or(f64::NAN)
    }

    /// `features`: the four dots on a rendered 640×480 frame (tracked).
    pub fn features(&mut self) -> f64 {
        self.extractor
            .extract(&self.frame)
            .map(|b| b[0].centre.u)
            .unwrap_or(f64::NAN)
    }

    /// `features_disturbed`: the same frame under the ratio's camera disturbances (a new
    /// frame index each time, so new noise), loaded and its four dots found. The frame is
    /// copied in each time (about a twentieth of the workload), where a run moves its rendered
    /// frame in. As in a run, the scan grid's noise of the next frame is drawn on the spare
    /// core, if there is one, while this one is timed: this is the run's thread's share.
    pub fn features_disturbed(&mut self) -> f64 {
        self.disturbed_frames += 1;
        self.disturbed
            .load(self.frame.clone(), self.disturbed_frames);
        self.disturbed_extractor
            .extract_from(&mut self.disturbed)
            .map(|b| b[0].centre.u)
            .unwrap_or(f64::NAN)
    }

    /// `render`: one 640×480 RGB + depth frame of the on-board camera.
    pub fn render(&mut self) -> usize {
        let cam = self.setup.robot.camera;
        self.renderer
            .render(&mut self.physics, View::Camera(cam), true)
            .map(|f| f.rgb.len())
            .unwrap_or(0)
    }

    /// `physics_step`: one MuJoCo step of the cabin scene.
    pub fn physics_step(&mut self) {
        self.physics.step();
    }

    /// The camera's id, to keep the optimizer honest in callers.
    pub fn camera_index(&self) -> usize {
        self.setup.robot.camera.index()
    }
}

/// The stack of the `sca` workload.
pub const SCA_STACK: &str = "(VS / P) << (CMC + JOINTS + SCA)";

/// Timing statistics of one workload [µs].
#[derive(Debug, Clone, Serialize)]
pub struct Stats {
    /// Median.
    pub median_us: f64,
    /// 90th percentile.
    pub p90_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Samples taken.
    pub samples: usize,
}

/// Times `f` `n` times (after a short warm-up) and returns the percentiles.
pub fn time<T>(n: usize, mut f: impl FnMut() -> T) -> Stats {
    for _ in 0..(n / 10).max(3) {
        std::hint::black_box(f());
    }
    let t: Vec<f64> = (0..n)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(f());
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    let p = crate::timing::TickStats::new(t);
    Stats {
        median_us: p.median,
        p90_us: p.p90,
        p99_us: p.p99,
        samples: n,
    }
}

/// Everything `floatsim bench` measures, in one process.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Each workload's statistics, by name, in the order measured.
    pub workloads: Vec<(&'static str, Stats)>,
    /// A default S_VS-P-CMC run of [`EXPERIMENT_S`] simulated seconds, images off: simulated
    /// seconds per wall second.
    pub realtime_factor: f64,
    /// That run's wall time per simulated second [µs].
    pub experiment_us_per_sim_s: f64,
    /// Its control ticks [µs].
    pub control_tick_in_run_us: TickStats,
    /// Its slowest control tick after the first second [µs].
    pub max_control_tick_after_1s_us: f64,
    /// Where its wall time went, and its floor ratio.
    pub breakdown: crate::timing::Breakdown,
    /// Wall time of a whole `floatsim reproduce` [s], if timed.
    pub reproduce_wall_s: Option<f64>,
    /// That wall time over the sum of its runs' wall times divided by its threads: 1 when no
    /// time goes to scheduling, writing or the report.
    pub reproduce_overhead_ratio: Option<f64>,
    /// Disturbances, physical self-collisions, a run's fixed cost, a sweep's scaling.
    pub ratios: ratios::RunRatios,
}

/// Simulated seconds of the benchmark's experiment.
pub const EXPERIMENT_S: f64 = 20.0;

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Setting up the workloads.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The experiment.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// The reproduction.
    #[error("`floatsim reproduce` failed during the benchmark: {0}")]
    Reproduce(String),
    /// The robot profile of `floatsim bench --robot`.
    #[error("bench --robot: {0}")]
    Robot(String),
}

/// Times every workload `samples` times (the render and features workloads a tenth of that),
/// a default run, and `floatsim reproduce` run by the binary `reproduce_with` if given.
pub fn run_suite(
    samples: usize,
    reproduce_with: Option<&std::path::Path>,
) -> Result<BenchReport, BenchError> {
    let mut w = Workloads::new()?;
    let workloads: Vec<(&'static str, Stats)> = vec![
        ("cmm", time(samples, || w.cmm())),
        ("jacobians", time(samples, || w.jacobians())),
        ("qp_level", time(samples, || w.qp_level())),
        (
            "qp_level_clarabel",
            time(samples / 4, || w.qp_level_clarabel()),
        ),
        ("control_tick", time(samples, || w.control_tick())),
        ("sca", time(samples, || w.sca_tick())),
        ("features", time(samples / 10, || w.features())),
        (
            "features_disturbed",
            time(samples / 10, || w.features_disturbed()),
        ),
        ("render", time(samples / 10, || w.render())),
        ("physics_step", time(samples, || w.physics_step())),
    ];
    let tmp = tempfile::tempdir().map_err(|e| BenchError::Reproduce(e.to_string()))?;
    let dir = RunDir::create(&tmp.path().join("run")).map_err(ExperimentError::from)?;
    let scenario = Scenario {
        duration: EXPERIMENT_S,
        images: false,
        ..Scenario::default()
    };
    let never = std::sync::atomic::AtomicBool::new(false);
    let outcome = run_experiment(scenario, &dir, &never, |_| {})?;
    let ratios = ratios::measure(tmp.path())?;
    let (reproduce_wall_s, reproduce_overhead_ratio) = match reproduce_with {
        None => (None, None),
        Some(exe) => {
            let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
            let out = tmp.path().join("reproduce");
            let start = Instant::now();
            let status = std::process::Command::new(exe)
                .args(["reproduce", "--threads", &threads.to_string(), "--out"])
                .arg(&out)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .status()
                .map_err(|e| BenchError::Reproduce(e.to_string()))?;
            if !status.success() {
                return Err(BenchError::Reproduce(status.to_string()));
            }
            let wall = start.elapsed().as_secs_f64();
            let mut runs = 0.0;
            for s in crate::runs::reproduce::STACKS {
                let text = std::fs::read_to_string(out.join(s.name).join("timing.json"))
                    .map_err(|e| BenchError::Reproduce(e.to_string()))?;
                let t: crate::timing::Timing = serde_json::from_str(&text)
                    .map_err(|e| BenchError::Reproduce(e.to_string()))?;
                runs += t.wall_time_s;
            }
            (Some(wall), Some(wall / (runs / threads as f64)))
        }
    };
    Ok(BenchReport {
        workloads,
        realtime_factor: outcome.timing.realtime_factor,
        experiment_us_per_sim_s: outcome.timing.wall_time_s * 1e6 / EXPERIMENT_S,
        control_tick_in_run_us: outcome.timing.control_tick_us,
        max_control_tick_after_1s_us: outcome.timing.max_control_tick_after_1s_us,
        breakdown: outcome.timing.breakdown,
        reproduce_wall_s,
        reproduce_overhead_ratio,
        ratios,
    })
}
