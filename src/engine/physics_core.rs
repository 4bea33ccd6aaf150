//! PhysicsCore: `mj_step` on a second core while the calling thread computes something that does
//! not read the physics (the next tick's command).
//!
//! A tick is about 0.1 ms, so the helper is one thread kept for the whole run that spins between
//! steps (a thread spawned per step, or a wake-up from sleep, costs about as much as the control
//! it would hide); it sleeps when no step has come for [`SPIN`]. The state changes hands by a swap
//! under a lock: while the helper steps it, the caller's `&mut Data` is borrowed by the call, so
//! nothing reads it in between.

use std::any::Any;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::engine::collision_skip::Step;
use crate::mujoco::{Data, Model};

/// How long the helper spins for the next step before it sleeps.
pub const SPIN: Duration = Duration::from_micros(300);

const IDLE: u8 = 0;
const POSTED: u8 = 1;
const DONE: u8 = 2;
const QUIT: u8 = 3;

/// A step handed over, and what it left.
struct Job {
    physics: Data,
    step: Step,
    /// MuJoCo's warnings on the helper's thread during the step.
    warnings: Vec<String>,
    seconds: f64,
    panic: Option<Box<dyn Any + Send>>,
}

struct Shared {
    state: AtomicU8,
    parked: AtomicBool,
    job: Mutex<Job>,
}

/// The helper thread that steps the physics.
pub struct PhysicsCore {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

fn lock(job: &Mutex<Job>) -> MutexGuard<'_, Job> {
    // A step that panicked was caught inside: the job is whole.
    job.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl PhysicsCore {
    /// A helper for states of `model` (it holds one of its own while it has none to step).
    pub fn new(model: &Arc<Model>) -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            state: AtomicU8::new(IDLE),
            parked: AtomicBool::new(false),
            job: Mutex::new(Job {
                physics: Data::new(Arc::clone(model)),
                step: Step::Full,
                warnings: Vec::new(),
                seconds: 0.0,
                panic: None,
            }),
        });
        let serving = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("floatsim-physics".into())
            .spawn(move || serve(&serving))?;
        Ok(PhysicsCore {
            shared,
            thread: Some(thread),
        })
    }

    /// Runs `step` on `physics` on the helper while `meanwhile` runs here. MuJoCo's warnings of
    /// the step are this thread's afterwards, as if it had stepped; a panic of the step reaches
    /// the caller.
    pub fn step_meanwhile<R>(
        &mut self,
        physics: &mut Data,
        step: Step,
        meanwhile: impl FnOnce() -> R,
    ) -> Overlapped<R> {
        let started = Instant::now();
        {
            let mut job = lock(&self.shared.job);
            std::mem::swap(&mut job.physics, physics);
            job.step = step;
        }
        self.shared.state.store(POSTED, Ordering::SeqCst);
        if self.shared.parked.load(Ordering::SeqCst) {
            if let Some(t) = &self.thread {
                t.thread().unpark();
            }
        }
        let value = meanwhile();
        let meanwhile_s = started.elapsed().as_secs_f64();
        let mut spins = 0u32;
        while self.shared.state.load(Ordering::Acquire) != DONE {
            spins = spins.saturating_add(1);
            if spins < 1 << 14 {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        let mut job = lock(&self.shared.job);
        std::mem::swap(&mut job.physics, physics);
        job.step = Step::Full;
        crate::mujoco::keep_warnings(std::mem::take(&mut job.warnings));
        let step_s = job.seconds;
        let panic = job.panic.take();
        drop(job);
        self.shared.state.store(IDLE, Ordering::Release);
        if let Some(p) = panic {
            std::panic::resume_unwind(p);
        }
        Overlapped {
            value,
            step_s,
            meanwhile_s,
            total_s: started.elapsed().as_secs_f64(),
        }
    }
}

/// What [`PhysicsCore::step_meanwhile`] returns: the value of what ran meanwhile, and the wall
/// times [s] of the step (on the helper), of what ran meanwhile, and of the whole.
pub struct Overlapped<R> {
    /// What ran meanwhile returned.
    pub value: R,
    /// The step on the helper.
    pub step_s: f64,
    /// What ran meanwhile (from the hand-over).
    pub meanwhile_s: f64,
    /// Hand-over to hand-back.
    pub total_s: f64,
}

/// Whether stepping on the helper pays: an overlapped tick should cost less than what ran
/// meanwhile plus a step here. On a machine busy with other processes the helper's core is
/// taken by turns and the hand-overs wait; then the overlap pauses for [`PAUSE_TICKS`] and is
/// tried again.
#[derive(Debug, Clone, Default)]
pub struct Payoff {
    /// A step here [s] (a running mean of the steps that were not overlapped).
    step_here_s: Option<f64>,
    /// Time an overlapped tick saved against running both here [s] (running mean).
    saved_s: f64,
    /// Overlapped ticks since the last verdict.
    overlapped: u32,
    /// No overlap before this tick.
    paused_until: u64,
}

/// When a run steps its physics on a helper core.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum StepAhead {
    /// When a core is spare and it pays ([`Payoff`]).
    #[default]
    WhenItPays,
    /// At every tick that allows it (the tests of bit-identity).
    Always,
    /// Never: every step here.
    Never,
}

/// A run's use of a helper core: when, the core (made at its first step), whether it pays, and
/// how many steps it ran.
#[derive(Default)]
pub struct Helper {
    when: StepAhead,
    core: Option<PhysicsCore>,
    payoff: Payoff,
    steps: u64,
}

impl Helper {
    /// A helper used `when`.
    pub fn new(when: StepAhead) -> Self {
        Helper {
            when,
            ..Helper::default()
        }
    }

    /// Whether tick `next`'s step should run on the helper (the tick allowing it).
    pub fn wanted(&self, next: u64) -> bool {
        match self.when {
            StepAhead::WhenItPays => crate::cores::spare() > 0 && self.payoff.allows(next),
            StepAhead::Always => true,
            StepAhead::Never => false,
        }
    }

    /// A step here took `s` [s].
    pub fn stepped_here(&mut self, s: f64) {
        self.payoff.stepped_here(s);
    }

    /// Physics steps the helper ran.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// `step` of `physics` towards tick `next` on the helper while `meanwhile` runs here (both
    /// here, one after the other, if no thread could be made); what `meanwhile` returned and
    /// the step's wall time [s].
    pub fn step_meanwhile<R>(
        &mut self,
        physics: &mut Data,
        step: Step,
        next: u64,
        meanwhile: impl FnOnce() -> R,
    ) -> (R, f64) {
        if self.core.is_none() {
            self.core = PhysicsCore::new(physics.model_arc()).ok();
        }
        match self.core.as_mut() {
            Some(core) => {
                let o = core.step_meanwhile(physics, step, meanwhile);
                self.payoff.overlapped(next, &o);
                self.steps += 1;
                (o.value, o.step_s)
            }
            None => {
                let started = Instant::now();
                step.run(physics);
                let step_s = started.elapsed().as_secs_f64();
                (meanwhile(), step_s)
            }
        }
    }
}

/// Overlapped ticks over which [`Payoff`] judges.
pub const JUDGED_OVER: u32 = 64;

/// Ticks the overlap pauses after it did not pay.
pub const PAUSE_TICKS: u64 = 4096;

impl Payoff {
    /// Whether tick `tick` may overlap (after a step here has been timed).
    pub fn allows(&self, tick: u64) -> bool {
        self.step_here_s.is_some() && tick >= self.paused_until
    }

    /// A step here took `s` [s].
    pub fn stepped_here(&mut self, s: f64) {
        self.step_here_s = Some(self.step_here_s.map_or(s, |m| m + (s - m) / 16.0));
    }

    /// Tick `tick` overlapped (`o`'s times).
    pub fn overlapped<R>(&mut self, tick: u64, o: &Overlapped<R>) {
        let Some(here) = self.step_here_s else {
            return;
        };
        let saved = o.meanwhile_s + here - o.total_s;
        self.saved_s += (saved - self.saved_s) / f64::from(JUDGED_OVER);
        self.overlapped += 1;
        if self.overlapped >= JUDGED_OVER {
            if self.saved_s < 0.0 {
                self.paused_until = tick + PAUSE_TICKS;
                self.saved_s = 0.0;
            }
            self.overlapped = 0;
        }
    }
}

impl Drop for PhysicsCore {
    fn drop(&mut self) {
        self.shared.state.store(QUIT, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            t.thread().unpark();
            let _ = t.join();
        }
    }
}

/// The helper's loop: wait for a step, run it, say so.
fn serve(shared: &Shared) {
    while wait_posted(shared) {
        {
            let mut guard = lock(&shared.job);
            let job = &mut *guard;
            let started = Instant::now();
            let (physics, step) = (&mut job.physics, &job.step);
            let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| step.run(physics)));
            job.seconds = started.elapsed().as_secs_f64();
            job.warnings = crate::mujoco::take_warnings();
            job.panic = ran.err();
        }
        shared.state.store(DONE, Ordering::Release);
    }
}

/// Spins for a posted step (sleeps after [`SPIN`]); false when told to quit.
fn wait_posted(shared: &Shared) -> bool {
    let mut since = Instant::now();
    let mut spins = 0u32;
    loop {
        match shared.state.load(Ordering::SeqCst) {
            POSTED => return true,
            QUIT => return false,
            _ => {}
        }
        spins = spins.wrapping_add(1);
        if spins % 64 != 0 || since.elapsed() < SPIN {
            std::hint::spin_loop();
            continue;
        }
        shared.parked.store(true, Ordering::SeqCst);
        // The caller posts, then looks at `parked`: one of the two sees the other.
        if matches!(shared.state.load(Ordering::SeqCst), IDLE | DONE) {
            std::thread::park();
        }
        shared.parked.store(false, Ordering::SeqCst);
        since = Instant::now();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn overlapped(meanwhile_s: f64, total_s: f64) -> Overlapped<()> {
        Overlapped {
            value: (),
            step_s: 0.0,
            meanwhile_s,
            total_s,
        }
    }

    #[test]
    fn the_overlap_pauses_when_it_costs_more_than_stepping_here_and_comes_back() {
        let mut p = Payoff::default();
        assert!(!p.allows(0), "not before a step here is timed");
        p.stepped_here(100e-6);
        // Saving 40 µs a tick: never paused.
        for tick in 1..1000 {
            assert!(p.allows(tick));
            p.overlapped(tick, &overlapped(50e-6, 110e-6));
        }
        // A busy machine: 1 ms a tick instead of 150 µs.
        let mut tick = 1000;
        while p.allows(tick) {
            p.overlapped(tick, &overlapped(50e-6, 1e-3));
            tick += 1;
            assert!(tick < 1000 + 2 * u64::from(JUDGED_OVER), "never paused");
        }
        // The tick that tipped it was the last overlapped one.
        let tipped = tick - 1;
        assert!(!p.allows(tipped + PAUSE_TICKS - 1));
        assert!(p.allows(tipped + PAUSE_TICKS));
    }

    fn pendulum() -> Arc<Model> {
        let xml = r#"<mujoco><option timestep="0.001" integrator="RK4"/><worldbody>
            <body><joint type="hinge" axis="0 1 0"/><geom type="capsule" size="0.05"
            fromto="0 0 0 0.3 0 0" mass="1"/></body></worldbody></mujoco>"#;
        Arc::new(Model::from_xml_string(xml).expect("model"))
    }

    #[test]
    fn steps_on_the_helper_give_the_states_of_steps_here() {
        let model = pendulum();
        let mut here = Data::new(Arc::clone(&model));
        let mut there = Data::new(Arc::clone(&model));
        here.qvel_mut()[0] = 1.0;
        there.qvel_mut()[0] = 1.0;
        let mut core = PhysicsCore::new(&model).expect("thread");
        for k in 0..50 {
            here.step();
            // Every tenth step waits past the spin, so the helper sleeps and is woken.
            if k % 10 == 0 {
                std::thread::sleep(SPIN * 3);
            }
            let o = core.step_meanwhile(&mut there, Step::Full, || k * 2);
            assert_eq!(o.value, k * 2);
            assert!(o.step_s >= 0.0 && o.total_s >= o.meanwhile_s);
        }
        assert_eq!(here.qpos(), there.qpos());
        assert_eq!(here.qvel(), there.qvel());
        assert_eq!(here.time(), there.time());
    }
}
