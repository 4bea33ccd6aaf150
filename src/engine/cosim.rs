//! The co-simulation loop: a schedule over four stages driven by the [`Clock`].
//!
//! Every physics tick k, in this order: the ground truth measures MuJoCo's state at t_k; the
//! camera renders it (at the camera rate); the recorder logs the row (at the log rate); the
//! command source (floatsim's stack or a user's controller) computes its command from what the
//! camera saw and sends it to the servos (at the control rate); then `mj_step` advances to t_k+1
//! under that command. So the `ctrl` applied over [t_k, t_k+1] is the command computed at tick k
//! (a unit test below pins it). The step is `mj_step` cut where `ctrl` is first read: its
//! forward pass up to the velocity stage runs at the start of tick k and is what the ground
//! truth and the camera read; the rest runs after the command ([`crate::mujoco::step_halves`]). A tick is two halves, [`Cosim::sense`] and [`Cosim::act`], so
//! that a caller that steps the loop (Python) can look at the observation in between.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::config::clock::Clock;
use crate::config::setup::Setup;
use crate::control::command_source::{CommandSource, Frame, TickInput};
use crate::control::context::Observation;
use crate::engine::camera::{CameraStage, Frames};
use crate::engine::collision_skip::{CollisionSkip, CollisionSteps};
use crate::engine::control::ControlStage;
use crate::engine::ground_truth::GroundTruth;
use crate::engine::recorder::Recorder;
use crate::mujoco::{Contact, Data, MujocoError, RenderQuality};
use crate::report::atomic::WriteError;
use crate::report::record::Row;
use crate::report::summary::{Summary, SummaryBuilder};
use crate::report::trace::Trace;
use crate::robot::collision_pairs::PairDistance;
use crate::scene::contact_probe::ContactProbe;
use crate::timing::{DurationHistogram, Stage, StageTimes};
use crate::vision::features::VisionError;

/// What a run produced (the files are written by `runs::experiment`).
pub struct RunResult {
    /// The figures.
    pub summary: Summary,
    /// The logged rows as typed columns, for the plots.
    pub trace: Trace,
    /// The frames kept for the report.
    pub frames: Frames,
    /// Wall times of the control ticks [µs] (controller step only).
    pub control_ticks: DurationHistogram,
    /// The slowest control tick after the first simulated second [µs].
    pub slowest_tick_after_1s_us: f64,
    /// Wall time per stage.
    pub stages: StageTimes,
    /// Round trips to an external controller [µs], if the source has them.
    pub round_trips: Option<crate::timing::TickStats>,
    /// Physics steps with and without MuJoCo's collision pass.
    pub collision_steps: CollisionSteps,
}

/// Trouble that ends a run early (the files written so far stay valid).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The renderer.
    #[error(transparent)]
    Mujoco(#[from] MujocoError),
    /// The feature extractor's settings.
    #[error(transparent)]
    Vision(#[from] VisionError),
    /// Writing the time series.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// Callbacks a caller can hook into a run.
pub trait Observer {
    /// Called every simulated second with the time [s].
    fn progress(&mut self, _t: f64) {}
    /// Called every `checkpoint` of simulated time with the summary so far, after the time
    /// series has been flushed to disk.
    fn checkpoint(&mut self, _summary: &Summary) {}
}

/// A run in progress: the stages, the physics state and the tick count.
pub struct Cosim {
    clock: Clock,
    total_ticks: u64,
    images: bool,
    physics: Data,
    truth: GroundTruth,
    camera: CameraStage,
    control: ControlStage,
    recorder: Recorder,
    contacts: ContactProbe,
    collision_skip: CollisionSkip,
    /// The physics' nearest pair of links at this tick, at a compared one.
    nearest: Option<PairDistance>,
    /// The contacts of the last collision pass of the step into this tick's state (the
    /// forward pass at the state runs its own before the probe reads them).
    stepped_contacts: Vec<Contact>,
    /// Whether this tick's step was begun at its measurement (its forward pass serves both).
    begun: bool,
    /// Working memory of the quaternions' check.
    scratch: Vec<f64>,
    builder: SummaryBuilder,
    observation: Observation,
    measured_joints: Vec<f64>,
    commanded_joints: Vec<f64>,
    /// The joint encoders at the current control tick (positions, velocities), hinge order.
    encoder_q: Vec<f64>,
    encoder_qdot: Vec<f64>,
    intrinsics: crate::vision::pinhole::CameraModel,
    hinges: Vec<crate::robot::parts::Hinge>,
    /// Where the base's pose starts in qpos.
    base_qpos: usize,
    tick: u64,
    times: StageTimes,
    /// Camera latency in physics ticks, and the features on their way to the controller (tick
    /// at which each arrives).
    latency_ticks: u64,
    in_flight: std::collections::VecDeque<(
        u64,
        Option<crate::control::tasks::visual_servo::FeatureMeasurement>,
    )>,
    /// The core this run keeps busy (others may help it only when a core is spare).
    _core: crate::cores::Claim,
}

impl Cosim {
    /// The loop of `setup` with its own stack in control, logging through `recorder`.
    pub fn new(setup: Setup, recorder: Recorder) -> Result<Self, RunError> {
        Self::with_source(setup, None, recorder)
    }

    /// The loop of `setup` with `source` in control (None: the setup's own stack), logging
    /// through `recorder`.
    pub fn with_source(
        setup: Setup,
        source: Option<Box<dyn CommandSource>>,
        recorder: Recorder,
    ) -> Result<Self, RunError> {
        let Setup {
            scenario,
            mut physics,
            robot,
            clock,
            camera,
            goal,
            controller,
            feet_held,
            contacts,
            ..
        } = setup;
        let quality = if scenario.render_quality_high {
            RenderQuality::High
        } else {
            RenderQuality::Fast
        };
        let source: Box<dyn CommandSource> = source.unwrap_or_else(|| Box::new(controller));
        let truth = GroundTruth::new(&mut physics, &robot, source.as_ref(), &goal, feet_held)?
            .with_attitude_target(scenario.attitude_target_rotation());
        let mut times = StageTimes::default();
        // The camera's GL context is made once per run: part of what the camera costs.
        let started = std::time::Instant::now();
        let camera_model = camera;
        let mut camera = CameraStage::new(
            &physics,
            robot.camera,
            camera,
            &goal,
            quality,
            scenario.images,
            scenario.camera_disturbance(),
        )?;
        camera.read_by_controller(source.reads_frames());
        times.add(Stage::Render, started);
        let total_ticks = clock.ticks(scenario.duration);
        let latency_ticks = clock.ticks(scenario.camera_latency);
        let in_flight = std::collections::VecDeque::with_capacity(
            (latency_ticks / clock.camera_every.max(1)) as usize + 2,
        );
        let n = robot.hinges.len();
        let mut builder = SummaryBuilder::new(source.name());
        builder.summary.self_collisions.left_out = truth.pairs_left_out();
        builder.summary.controller_notes = source.notes();
        builder.summary.self_collisions.distances = truth.mesh_distances();
        builder.summary.initial_momentum = crate::report::summary::InitialMomentum {
            measured: truth.initial_momentum(),
            controller: source.initial_momentum(),
        };
        builder.summary.self_collisions.mode = scenario.self_collision_mode().name().to_string();
        let collision_skip = CollisionSkip::new(physics.model_arc(), robot.base);
        Ok(Cosim {
            clock,
            total_ticks,
            images: scenario.images,
            camera,
            control: ControlStage::new(source, robot.hinges.clone()),
            recorder,
            contacts,
            collision_skip,
            nearest: None,
            stepped_contacts: Vec::new(),
            begun: false,
            scratch: Vec::new(),
            builder,
            observation: Observation::default(),
            measured_joints: vec![0.0; n],
            commanded_joints: vec![0.0; n],
            encoder_q: vec![0.0; n],
            encoder_qdot: vec![0.0; n],
            intrinsics: camera_model,
            hinges: robot.hinges.clone(),
            base_qpos: robot.base_qpos,
            truth,
            physics,
            tick: 0,
            latency_ticks,
            in_flight,
            times,
            _core: crate::cores::Claim::new(),
        })
    }

    /// The physics state.
    pub fn physics(&self) -> &Data {
        &self.physics
    }

    /// The command source in control (its commanded configuration).
    pub fn source(&self) -> &dyn CommandSource {
        self.control.source()
    }

    /// Simulated time of the current tick [s].
    pub fn time(&self) -> f64 {
        self.clock.time(self.tick)
    }

    /// Whether the current tick is a control tick: [`Cosim::act`] will ask the source for a
    /// command.
    pub fn at_control_tick(&self) -> bool {
        self.tick.is_multiple_of(self.clock.control_every)
    }

    /// What the source sees at the current tick (after [`Cosim::sense`]).
    pub fn input(&self) -> TickInput<'_> {
        tick_input(
            self.clock.time(self.tick),
            &self.encoder_q,
            &self.encoder_qdot,
            &self.camera,
            &self.observation,
            &self.intrinsics,
        )
    }

    /// Runs MuJoCo's collision pass at every physics step, as `mj_step` does (the reference
    /// that leaving it out where no contact can occur is tested against).
    pub fn collide_every_step(&mut self) {
        self.collision_skip.every_step();
    }

    /// Physics steps so far with and without MuJoCo's collision pass.
    pub fn collision_steps(&self) -> CollisionSteps {
        self.collision_skip.steps()
    }

    /// The summary so far.
    pub fn summary(&self) -> &Summary {
        &self.builder.summary
    }

    /// Runs tick k: measure, camera, record, control, `mj_step` to t_k+1. Returns false when
    /// the run is over (its end, `interrupted`, or trouble recorded in the summary).
    pub fn advance(
        &mut self,
        interrupted: bool,
        observer: &mut dyn Observer,
    ) -> Result<bool, RunError> {
        Ok(self.sense(interrupted, observer)? && self.act(observer)?)
    }

    /// The first half of tick k: measure, camera, record. Returns false when the run is over
    /// (its end, `interrupted`, or trouble recorded in the summary).
    pub fn sense(
        &mut self,
        interrupted: bool,
        observer: &mut dyn Observer,
    ) -> Result<bool, RunError> {
        let (tick, clock) = (self.tick, self.clock);
        let t = clock.time(tick);
        let started = std::time::Instant::now();
        let at_end = tick >= self.total_ticks;
        let last = at_end || interrupted;
        let logged = tick.is_multiple_of(clock.log_every) || last;
        // The base's attitude as an IMU measures it (a reorientation plans from it).
        let b = &self.physics.qpos()[self.base_qpos..self.base_qpos + 7];
        self.observation.base_attitude = Some([b[3], b[4], b[5], b[6]]);
        // Physics trouble ends the run with what was recorded so far (checked before the
        // step's own checks, which reset a bad state).
        let trouble = self.truth.trouble(&self.physics, t);
        self.times.add(Stage::GroundTruth, started);
        if let Some(why) = trouble {
            self.builder.summary.stopped_early = Some(why);
            return Ok(false);
        }
        let compared = tick.is_multiple_of(clock.control_every) || last;
        let measured = self.measure(
            tick.is_multiple_of(clock.camera_every) || logged,
            compared,
            last,
        );

        // Camera: what the robot sees in the physics state.
        if tick.is_multiple_of(clock.camera_every) {
            self.camera.frame(
                &mut self.physics,
                t,
                tick / clock.camera_every,
                &mut self.builder,
            )?;
            // Features reach the controller `latency` ticks after their frame.
            self.in_flight
                .push_back((tick + self.latency_ticks, self.camera.seen().features));
        }
        while self.in_flight.front().is_some_and(|(due, _)| *due <= tick) {
            let (_, features) = self.in_flight.pop_front().expect("checked");
            self.observation.features = features;
        }
        let external_every = self.total_ticks / 3;
        if self.images
            && (tick == 0 || at_end || (external_every > 0 && tick.is_multiple_of(external_every)))
            && self.camera.external_views() < 4
        {
            let c = measured.com;
            self.camera
                .external_view(&mut self.physics, t, [c.x, c.y, c.z])?;
        }

        let control_tick = tick.is_multiple_of(clock.control_every);
        if control_tick || last {
            self.compare_and_record(measured, t, last)?;
        }
        if last {
            self.builder.summary.interrupted = interrupted && !at_end;
            return Ok(false);
        }
        if tick > 0 && tick.is_multiple_of(clock.ticks(10.0).max(1)) {
            let started = std::time::Instant::now();
            self.recorder.flush()?;
            observer.checkpoint(&self.builder.summary);
            self.times.add(Stage::Recording, started);
        }
        if tick.is_multiple_of(clock.physics_hz) {
            observer.progress(t);
        }
        if control_tick {
            let (q, qdot) = (self.physics.qpos(), self.physics.qvel());
            for ((h, eq), ev) in self
                .hinges
                .iter()
                .zip(&mut self.encoder_q)
                .zip(&mut self.encoder_qdot)
            {
                *eq = q[h.qpos];
                *ev = qdot[h.dof];
            }
        }
        Ok(true)
    }

    /// The ground truth at this tick, the physics' nearest pair at a `compared` one. Before
    /// the `last` tick, the step to the next tick begins here when it can: its forward pass up
    /// to the velocity stage computes what the ground truth and the camera read at this state.
    /// It cannot when `mj_step`'s own `mj_kinematics` would normalize the base quaternion once
    /// more than the measurement's (it does so in the last bits now and then): the measurement
    /// then computes what it reads itself, and the step runs whole, as without the split.
    fn measure(
        &mut self,
        with_camera: bool,
        compared: bool,
        last: bool,
    ) -> crate::engine::ground_truth::Measured {
        let started = std::time::Instant::now();
        self.physics.contacts_into(&mut self.stepped_contacts);
        self.begun = !last && self.physics.normalizes_once(&mut self.scratch);
        if !self.begun {
            let measured = self.truth.measure(&mut self.physics, with_camera);
            self.nearest = compared
                .then(|| self.truth.nearest_pair(&self.physics))
                .flatten();
            self.times.add(Stage::GroundTruth, started);
            return measured;
        }
        self.collision_skip.begin(&mut self.physics);
        let placed = self.times.add(Stage::Physics, started);
        self.nearest = compared
            .then(|| self.truth.nearest_pair(&self.physics))
            .flatten();
        let bound = self.skip_bound(compared);
        let bounded = self.times.add(Stage::GroundTruth, placed);
        self.collision_skip.forward(&mut self.physics, bound);
        let forwarded = self.times.add(Stage::Physics, bounded);
        let measured = self.truth.measure_forwarded(&mut self.physics, with_camera);
        self.times.add(Stage::GroundTruth, forwarded);
        measured
    }

    /// A bound from below on every pair's distance at this tick's state, to leave the
    /// collision pass out with (None: not worth one, or unknown): the `compared` tick's
    /// nearest pair, else the distances computed for it.
    fn skip_bound(&self, compared: bool) -> Option<f64> {
        match self.nearest {
            _ if !self.collision_skip.can_skip() => None,
            nearest if compared => nearest
                .map(|d| d.closest.distance.min(self.truth.rigid_distance()))
                .filter(|_| self.truth.covers_every_pair()),
            _ => self.truth.nearest_bound(&self.physics),
        }
    }

    /// The second half of tick k (after [`Cosim::sense`] returned true): at a control tick the
    /// source commands on its own configuration and the joint references go to the servos; then
    /// `mj_step` to t_k+1. Returns false when the source's error ended the run (recorded in the
    /// summary).
    pub fn act(&mut self, _observer: &mut dyn Observer) -> Result<bool, RunError> {
        let t = self.clock.time(self.tick);
        if self.at_control_tick() {
            if self.camera.seen().lost {
                self.builder.summary.features_lost_ticks += 1;
            }
            let started = std::time::Instant::now();
            let input = tick_input(
                t,
                &self.encoder_q,
                &self.encoder_qdot,
                &self.camera,
                &self.observation,
                &self.intrinsics,
            );
            let ticked = self
                .control
                .tick(&input, &mut self.physics, &mut self.builder);
            self.times.add(Stage::Control, started);
            if let Err(e) = ticked {
                self.builder.summary.stopped_early =
                    Some(format!("controller error at t = {t} s: {e}"));
                return Ok(false);
            }
        }
        let started = std::time::Instant::now();
        if self.begun {
            self.collision_skip.finish(&mut self.physics);
        } else {
            let bound = self.skip_bound(self.at_control_tick());
            self.collision_skip.step(&mut self.physics, bound);
        }
        self.begun = false;
        self.times.add(Stage::Physics, started);
        self.tick += 1;
        Ok(true)
    }

    /// Ground truth against command (summary and contacts) at a control tick, and the row if
    /// it is a logged one.
    fn compare_and_record(
        &mut self,
        measured: crate::engine::ground_truth::Measured,
        t: f64,
        last: bool,
    ) -> Result<(), RunError> {
        let started = std::time::Instant::now();
        let controller = self.control.source();
        let logged = self.tick.is_multiple_of(self.clock.log_every) || last;
        let c = self
            .truth
            .compare(&self.physics, measured, self.nearest, controller, logged);
        self.truth
            .summarize(&c, &self.physics, controller, t, &mut self.builder);
        let compared = self.times.add(Stage::GroundTruth, started);
        let nearest = c
            .measured_nearest
            .map(|(d, _)| d.min(self.truth.rigid_distance()));
        let depth = self
            .contacts
            .probe(&self.physics, &self.stepped_contacts, nearest);
        let probe = &self.contacts;
        self.builder
            .contacts(probe.pairs(), depth, |p| probe.pair_name(p));
        let n_pairs = probe.pairs().len();
        let probed = self.times.add(Stage::ContactProbe, compared);
        if !logged {
            return Ok(());
        }
        self.truth.log_pairs(&self.physics, &mut self.builder);
        let logged = self.times.add(Stage::GroundTruth, probed);
        let robot_q = self.physics.qpos();
        let commanded_q = controller.configuration().qpos();
        let hinges = controller.robot().hinges.iter();
        for ((h, m), cmd) in hinges
            .zip(&mut self.measured_joints)
            .zip(&mut self.commanded_joints)
        {
            *m = robot_q[h.qpos];
            *cmd = commanded_q[h.qpos];
        }
        let seen = self.camera.seen();
        let contact_pairs = self
            .contacts
            .pairs()
            .iter()
            .map(|&p| self.contacts.pair_name(p))
            .collect::<Vec<_>>()
            .join(";");
        let row = Row {
            time: t,
            commanded_base: c.commanded_base,
            measured_base: c.measured.base,
            commanded_base_yaw_deg: c.commanded_base_yaw_deg,
            measured_base_yaw_deg: c.measured_base_yaw_deg,
            base_orientation_error_deg: c.orientation_error_deg,
            measured_com: [c.measured.com.x, c.measured.com.y, c.measured.com.z],
            measured_linear_momentum: c.measured.linear,
            measured_angular_momentum: c.measured.angular,
            commanded_momentum: self.control.commanded_momentum(),
            measured_linear_momentum_drift: c.measured.linear_drift,
            measured_angular_momentum_drift: c.measured.angular_drift,
            commanded_momentum_residual: self.control.momentum_residual(),
            visual_error_px: seen.visual_error_px,
            feature_errors_px: seen.feature_errors_px,
            features_lost: seen.lost as u8,
            qp_status: self.control.status(),
            contacts: n_pairs,
            contact_pairs: &contact_pairs,
            feet_drift_mm: c.feet_drift_mm,
            max_penetration_mm: depth * 1000.0,
            measured_min_self_distance_mm: c.measured_nearest.map_or(f64::NAN, |d| d.0 * 1000.0),
            measured_nearest_pair: c.measured_nearest.map_or("", |d| self.truth.pair_name(d.1)),
            commanded_min_self_distance_mm: c.commanded_nearest.map_or(f64::NAN, |d| d * 1000.0),
            measured_joints: &self.measured_joints,
            commanded_joints: &self.commanded_joints,
            camera: c.measured.camera_pose.unwrap_or([f64::NAN; 7]),
            camera_goal_error: c
                .camera_goal_error
                .map_or([f64::NAN; 2], |(mm, deg)| [mm, deg]),
            features_px: pixels(seen.detected_px.as_ref()),
            desired_px: pixels(Some(self.camera.desired_px())),
            task_error: self.control.task_error(),
            qpos: self.physics.qpos(),
            qvel: self.physics.qvel(),
            qacc_warmstart: self.physics.qacc_warmstart(),
        };
        self.recorder.record(&row)?;
        self.times.add(Stage::Recording, logged);
        Ok(())
    }

    /// Ends the run: flushes the time series and hands over what it produced.
    pub fn finish(mut self) -> Result<RunResult, RunError> {
        let started = std::time::Instant::now();
        let trace = self.recorder.finish()?;
        self.times.add(Stage::Recording, started);
        let (frames, camera_times) = self.camera.into_frames();
        self.times.merge(&camera_times);
        let (control_ticks, slowest_tick_after_1s_us, round_trips) = self.control.finish();
        Ok(RunResult {
            summary: self.builder.finish(),
            trace,
            frames,
            control_ticks,
            slowest_tick_after_1s_us,
            stages: self.times,
            round_trips,
            collision_steps: self.collision_skip.steps(),
        })
    }
}

/// What the source sees: `t`, the encoders, the features that reached the controller in
/// pixels, the desired ones, the last frame and the stack's observation.
fn tick_input<'a>(
    t: f64,
    q: &'a [f64],
    qdot: &'a [f64],
    camera: &'a CameraStage,
    observation: &'a Observation,
    intrinsics: &crate::vision::pinhole::CameraModel,
) -> TickInput<'a> {
    TickInput {
        t,
        q,
        qdot,
        features_px: observation
            .features
            .as_ref()
            .map(|f| f.points.map(|p| intrinsics.to_pixel(p))),
        desired_px: camera.desired_px(),
        frame: camera.latest().map(|s| Frame {
            time: s.time,
            image: &s.image,
        }),
        observation,
    }
}

/// Four pixel points as u0 v0 … u3 v3 (NaN when there are none).
fn pixels(points: Option<&[crate::vision::pixel::PixelPoint; 4]>) -> [f64; 8] {
    let mut out = [f64::NAN; 8];
    if let Some(p) = points {
        for (k, q) in p.iter().enumerate() {
            out[2 * k] = q.u;
            out[2 * k + 1] = q.v;
        }
    }
    out
}

/// Runs the experiment to its end, to an interruption, or to physics trouble.
pub fn run(
    setup: Setup,
    recorder: Recorder,
    interrupt: &AtomicBool,
    observer: &mut dyn Observer,
) -> Result<RunResult, RunError> {
    let mut cosim = Cosim::new(setup, recorder)?;
    while cosim.advance(interrupt.load(Ordering::Relaxed), observer)? {}
    cosim.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::scenario::Scenario;

    struct Quiet;
    impl Observer for Quiet {}

    #[test]
    fn the_ctrl_applied_over_a_tick_is_the_command_computed_at_that_tick() {
        let setup = Setup::new(Scenario {
            duration: 0.05,
            images: false,
            ..Scenario::default()
        })
        .unwrap();
        let hinges = setup.robot.hinges.clone();
        let layout = crate::report::record::Layout::of(&setup);
        let mut cosim = Cosim::new(setup, Recorder::discard(&layout)).unwrap();
        let mut changed = 0;
        for k in 0..40u64 {
            let before = cosim.physics().clone();
            assert!(cosim.advance(false, &mut Quiet).unwrap());
            assert!((cosim.physics().time() - cosim.clock.time(k + 1)).abs() < 1e-12);
            // The command of tick k: the controller's posture after its k-th step.
            let q = cosim.source().configuration().qpos();
            let command: Vec<f64> = hinges.iter().map(|h| q[h.qpos]).collect();
            // Replaying the step from the state at t_k under that command gives t_k+1 (to
            // rounding: MuJoCo's derived quantities were computed in another order).
            let mut replay = before.clone();
            for (h, &c) in hinges.iter().zip(&command) {
                replay.ctrl_mut()[h.actuator] = c;
            }
            replay.step();
            let gap = |a: &Data| {
                a.qvel()
                    .iter()
                    .zip(cosim.physics().qvel())
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            };
            assert!(gap(&replay) < 1e-12, "tick {k}: {:e}", gap(&replay));
            // ... and not under the previous command (so a wrong order would show).
            if before.ctrl() != replay.ctrl() {
                changed += 1;
                let mut stale = before.clone();
                stale.step();
                assert!(gap(&stale) > 1e-9, "tick {k}: {:e}", gap(&stale));
            }
        }
        assert!(changed > 30, "the command changed at only {changed} ticks");
    }
}
