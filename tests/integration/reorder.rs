//! The particle storage re-sorted by cell (`solver.reorder_interval`, `Sph::reorder_by_cell`):
//! a renumbering, not a change of the physics. Checked against the run that keeps its storage
//! order (the reference: the same scene with `reorder_interval = 0`): the same particles in the
//! same places with the same velocities and densities to the rounding that the reordered sums
//! bring; the storage really is in cell order after a re-sort; and the re-sorting run is the same
//! bits on any thread count. (A checkpoint taken between two re-sorts continues to the same
//! bits: `checkpoint.rs`.)

use nalgebra::Vector2;
use swellsph::fluid::Newtonian;
use swellsph::kernel::QuinticSpline;
use swellsph::particles::{Kind, Particles};
use swellsph::run::scene_solver;
use swellsph::scene::Scene;

/// The benchmark die at ny = 6 (dx = H/6, 30 columns in the die), from the developed profile,
/// with the storage re-sorted every `interval` steps.
fn die(interval: usize) -> Scene {
    let sets: Vec<String> = [
        "resolution.ny=6".to_string(),
        "forcing.initial_velocity=developed".to_string(),
        format!("solver.reorder_interval={interval}"),
    ]
    .to_vec();
    Scene::load("die-swell-benchmark", &sets).expect("valid")
}

/// The particles after `steps` steps of `scene` on `threads` threads.
fn run(scene: &Scene, steps: usize, threads: usize) -> Particles {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    pool.install(|| {
        let mut s = scene_solver(
            scene,
            QuinticSpline,
            Newtonian {
                mu: scene.fluid.viscosity,
            },
        );
        let dt = scene.derived().dt;
        for _ in 0..steps {
            s.step(dt).expect("stable");
        }
        s.particles
    })
}

/// Steps of the comparison: 400 steps of 3.2e-5 s at ny = 6 (12.8 ms), in which the inflow
/// converts about 7.7 columns (U = 1 m/s, dx = H/6 = 1.67 mm) and appends their copies to the
/// storage, and the re-sort renumbers every particle (686 of 686, measured).
const STEPS: usize = 400;

/// Largest distance between a particle of the re-sorted run and its partner in the reference
/// \[m\]. Measured: 7.0e-17 m after 400 steps (the reordered sums differ in the last bits; the
/// developed flow at ny = 6 does not amplify that within 12.8 ms). 1e-10 m is 6e-8 dx, far above
/// the measured rounding and far below what a renumbering error does: a per-particle array left
/// unpermuted moves a particle by its neighbour's v̂ Δt, about 3e-5 m, within a step.
const POSITION_TOLERANCE: f64 = 1e-10;

#[test]
fn the_re_sorted_die_is_the_same_flow_to_rounding() {
    let reference = run(&die(0), STEPS, 2);
    let sorted = run(&die(50), STEPS, 2);
    assert_eq!(reference.len(), sorted.len(), "particle count");
    assert!(reference.len() > 500, "a die, not an empty run");
    // Partners by position (brute force: the reference is the obviously correct one).
    let mut moved = 0;
    let (mut dx_max, mut dv_max, mut drho_max): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let mut taken = vec![false; reference.len()];
    for k in 0..sorted.len() {
        let (j, d) = (0..reference.len())
            .filter(|&j| !taken[j] && reference.kind[j] == sorted.kind[k])
            .map(|j| (j, (reference.x[j] - sorted.x[k]).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a partner of the same kind");
        taken[j] = true;
        if j != k {
            moved += 1;
        }
        dx_max = dx_max.max(d);
        dv_max = dv_max.max((reference.v[j] - sorted.v[k]).norm());
        drho_max = drho_max.max((reference.rho[j] - sorted.rho[k]).abs());
        assert_eq!(reference.mass[j], sorted.mass[k], "mass of particle {k}");
        if !sorted.kind[k].is_moving() {
            // Wall and dummy particles do not move: their positions and reflections are the
            // initial ones, exactly.
            assert_eq!(reference.x[j], sorted.x[k]);
            assert_eq!(reference.mirror[j], sorted.mirror[k]);
        }
    }
    // Not vacuous: the re-sort renumbered most particles.
    assert!(
        moved > sorted.len() / 2,
        "only {moved} of {} particles renumbered",
        sorted.len()
    );
    assert!(
        dx_max <= POSITION_TOLERANCE,
        "positions differ by {dx_max:e} m"
    );
    // Velocities to 1e-8 m/s (1e-8 of U) and densities to 1e-8 kg/m³ (1e-11 of ρ0): the same
    // rounding, measured 9.6e-15 m/s and 3.4e-13 kg/m³.
    assert!(dv_max <= 1e-8, "velocities differ by {dv_max:e} m/s");
    assert!(drho_max <= 1e-8, "densities differ by {drho_max:e} kg/m³");
}

#[test]
fn after_a_re_sort_the_storage_is_in_cell_order() {
    let scene = die(50);
    let p = run(&scene, 50, 2);
    let d = scene.derived();
    let radius = d.support_radius;
    let lo =
        p.x.iter()
            .fold(Vector2::repeat(f64::INFINITY), |a, x| a.inf(x));
    let hi =
        p.x.iter()
            .fold(Vector2::repeat(f64::NEG_INFINITY), |a, x| a.sup(x));
    let nx = ((hi.x - lo.x) / radius).floor() as usize + 1;
    let cell = |x: &Vector2<f64>| {
        let cx = ((x.x - lo.x) / radius).floor() as usize;
        let cy = ((x.y - lo.y) / radius).floor() as usize;
        cy * nx + cx
    };
    let cells: Vec<usize> = p.x.iter().map(cell).collect();
    assert!(cells.windows(2).all(|w| w[0] <= w[1]), "not in cell order");
    // The fresh lattice is not in this order (boundary rows, the buffer, then the fluid), so the
    // check can fail: the unsorted run at the same step is out of order.
    let unsorted = run(&die(0), 50, 2);
    let cells: Vec<usize> = unsorted.x.iter().map(cell).collect();
    assert!(!cells.windows(2).all(|w| w[0] <= w[1]));
    assert!(p.kind.contains(&Kind::Inflow) && p.kind.contains(&Kind::Dummy));
}

#[test]
fn the_re_sorting_die_does_not_depend_on_the_thread_count() {
    let a = run(&die(25), 120, 1);
    let b = run(&die(25), 120, 3);
    let bits = |v: &[Vector2<f64>]| -> Vec<[u64; 2]> {
        v.iter().map(|x| [x.x.to_bits(), x.y.to_bits()]).collect()
    };
    assert!(!a.is_empty());
    assert!(bits(&a.x) == bits(&b.x), "positions differ");
    assert!(bits(&a.v) == bits(&b.v), "velocities differ");
    assert!(
        a.rho == b.rho && a.kind == b.kind,
        "densities or kinds differ"
    );
}
