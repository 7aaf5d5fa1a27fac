//! No allocation inside a WSPH step: once the workspaces have grown (the first steps), a step of
//! the channel and of the die allocates nothing. A counting global allocator counts
//! every allocation of this test binary; the tests run one at a time (a lock), so that one
//! test's allocations are not counted in another's.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use swellsph::kernel::QuinticSpline;
use swellsph::run::scene_solver;
use swellsph::scene::Scene;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Allocations of `steps` steps after `warm` steps, on one thread (a thread pool of one, so
/// that rayon's own bookkeeping does not count: a parallel section allocates its job records).
fn allocations_per_step<S: FnMut()>(mut step: S, warm: usize, steps: usize) -> usize {
    for _ in 0..warm {
        step();
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..steps {
        step();
    }
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

/// Allocations in 20 steps of `scene` (second-order law, quintic), after 5 warm-up steps.
fn scene_allocations(name: &str, sets: &[&str]) -> usize {
    let _lock = ONE_AT_A_TIME.lock().unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(name, &sets).unwrap();
    let law = scene.second_order_fluid();
    let mut solver = scene_solver(&scene, QuinticSpline, law);
    let dt = scene.derived().dt;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| allocations_per_step(|| solver.step(dt).unwrap(), 5, 20))
}

#[test]
fn a_wsph_channel_step_allocates_nothing() {
    let n = scene_allocations("channel-second-order-coarse", &[]);
    assert_eq!(n, 0, "{n} allocations in 20 steps");
}

#[test]
fn a_wsph_die_step_allocates_nothing() {
    // The default die from rest: inflow buffer, free surface, wall fits (no particle leaves or
    // enters in these 25 steps, so the particle arrays keep their length).
    let n = scene_allocations("die-swell", &[]);
    assert_eq!(n, 0, "{n} allocations in 20 steps");
}
