//! After a warm-up, a control tick allocates nothing on the heap, on every stack `reproduce`
//! runs: every buffer lives in a workspace sized once (a counting global allocator, in this
//! test binary only, proves it).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::control::context::Observation;
use floatsim::control::tasks::visual_servo::FeatureMeasurement;
use floatsim::runs::reproduce::scenarios;

/// Counts the allocations made while `COUNTING` is set (on any thread; the test runs alone).
struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: defers every call to the system allocator unchanged; it only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The features the camera sees at t = 0, moved a little each tick so that the servo keeps working.
fn observation(setup: &Setup, tick: usize) -> Observation {
    let g = &setup.goal;
    let points = g.dots_world.map(|d| {
        setup
            .camera
            .project(&g.world_from_optical_initial, &d)
            .expect("the pattern is in view at t = 0")
    });
    let shift = 1e-4 * tick as f64;
    Observation {
        features: Some(FeatureMeasurement {
            points: points.map(|p| floatsim::vision::pinhole::ImagePoint {
                x: p.0.x + shift,
                y: p.0.y,
            }),
            depths: points.map(|p| p.1),
        }),
        ..Default::default()
    }
}

#[test]
fn a_control_tick_allocates_nothing_after_warm_up_on_every_stack() {
    for (name, scenario) in scenarios(&Scenario::default()) {
        let mut setup = Setup::new(scenario).unwrap();
        let observations: Vec<Observation> = (0..1200).map(|k| observation(&setup, k)).collect();
        for obs in &observations[..200] {
            setup.controller.step(obs).unwrap();
        }
        ALLOCATIONS.store(0, Ordering::Relaxed);
        COUNTING.store(true, Ordering::Relaxed);
        for obs in &observations[200..] {
            let _ = setup.controller.step(obs);
        }
        COUNTING.store(false, Ordering::Relaxed);
        let n = ALLOCATIONS.load(Ordering::Relaxed);
        assert_eq!(n, 0, "{name}: {n} allocations in 1000 ticks");
    }
}
