//! The two pressure solvers on real PPE matrices (which is faster at which size).
//!
//! `cargo bench --bench ppe`. Systems: the die-swell scene's ISPH PPE after 20 steps from rest
//! (Newtonian), at three resolutions (50 × 7, 100 × 13 — the default — and 200 × 25 particles in
//! the die). Per solve: BiCGSTAB (Jacobi, relative tolerance 1e-8) from a zero start, BiCGSTAB
//! warm-started from the solution of the previous step's system (the run's situation), and sparse
//! LU with a fresh symbolic factorisation and with the symbolic factorisation reused.

use divan::Bencher;
use swellsph::ppe::{Bicgstab, PpeSystem, PressureSolver, SparseLu};
use swellsph::run::sample_ppe;
use swellsph::scene::Scene;

fn main() {
    divan::main();
}

const SIZES: [(usize, usize); 3] = [(50, 7), (100, 13), (200, 25)];

fn system(nx: usize, ny: usize, steps: usize) -> PpeSystem {
    let sets = [
        "fluid.psi1=0".to_string(),
        format!("resolution.nx={nx}"),
        format!("resolution.ny={ny}"),
    ];
    let scene = Scene::load("die-swell", &sets).expect("scene");
    let mut sys = sample_ppe(&scene, steps).expect("stable start");
    sys.abs_tolerance = 0.0;
    sys
}

fn bicgstab() -> Bicgstab {
    Bicgstab {
        tolerance: 1e-8,
        max_iterations: 10_000,
    }
}

#[divan::bench(args = SIZES)]
fn bicgstab_cold(bencher: Bencher, size: (usize, usize)) {
    let sys = system(size.0, size.1, 20);
    bencher.bench_local(|| {
        let mut p = vec![0.0; sys.a.n];
        bicgstab().solve(&sys, &mut p).unwrap()
    });
}

#[divan::bench(args = SIZES)]
fn bicgstab_warm(bencher: Bencher, size: (usize, usize)) {
    // The previous step's pressure on this step's unknowns (same particle order).
    let prev = system(size.0, size.1, 19);
    let sys = system(size.0, size.1, 20);
    let mut p_prev = vec![0.0; prev.a.n];
    bicgstab().solve(&prev, &mut p_prev).unwrap();
    let mut start = vec![0.0; sys.a.n];
    for (r, &i) in sys.particle_of.iter().enumerate() {
        if let Some(k) = prev.particle_of.iter().position(|&j| j == i) {
            start[r] = p_prev[k];
        }
    }
    bencher.bench_local(|| {
        let mut p = start.clone();
        bicgstab().solve(&sys, &mut p).unwrap()
    });
}

#[divan::bench(args = SIZES)]
fn lu_fresh(bencher: Bencher, size: (usize, usize)) {
    let sys = system(size.0, size.1, 20);
    bencher.bench_local(|| {
        let mut p = vec![0.0; sys.a.n];
        SparseLu::default().solve(&sys, &mut p).unwrap()
    });
}

#[divan::bench(args = SIZES)]
fn lu_reused_symbolic(bencher: Bencher, size: (usize, usize)) {
    let sys = system(size.0, size.1, 20);
    let mut lu = SparseLu::default();
    let mut p = vec![0.0; sys.a.n];
    lu.solve(&sys, &mut p).unwrap();
    bencher.bench_local(|| lu.solve(&sys, &mut p).unwrap());
}
