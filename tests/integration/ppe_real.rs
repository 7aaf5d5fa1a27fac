//! The pressure solvers on real PPE matrices: systems assembled by ISPH runs of the die and
//! of the second-order channel, solved by BiCGSTAB (Jacobi- and multigrid-preconditioned) and by
//! sparse LU.

use swellsph::amg::AmgParams;
use swellsph::ppe::{AmgBicgstab, Bicgstab, PpeSystem, PressureSolver, SparseLu};
use swellsph::run::sample_ppe;
use swellsph::scene::Scene;

/// The PPE of step `steps` of an ISPH run of `scene` (Newtonian).
fn system_after(scene: &str, sets: &[&str], steps: usize) -> PpeSystem {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(scene, &sets).unwrap();
    sample_ppe(&scene, steps).unwrap()
}

/// BiCGSTAB at relative tolerance 1e-10 (no volume floor) and the direct solve agree to
/// ‖Δp‖/‖p‖ < 1e-6: the iterate's error is at most κ(A) times its residual, and κ of these
/// Jacobi-scaled matrices is below 1e4 (measured iteration counts of 100–200 suggest κ ~ 1e4).
fn agree(sys: &PpeSystem) -> f64 {
    agree_with(
        sys,
        &mut Bicgstab {
            tolerance: 1e-10,
            max_iterations: 5000,
        },
    )
}

/// [`agree`] for the iterative solver `it` (set to relative tolerance 1e-10).
fn agree_with(sys: &PpeSystem, it: &mut dyn PressureSolver) -> f64 {
    let mut p_lu = vec![0.0; sys.a.n];
    let lu = SparseLu::default().solve(sys, &mut p_lu).unwrap();
    assert!(lu.residual < 1e-10, "LU residual {:e}", lu.residual);
    let mut sys = sys.clone();
    sys.abs_tolerance = 0.0;
    let mut p_it = vec![0.0; sys.a.n];
    let it = it.solve(&sys, &mut p_it).unwrap();
    assert!(
        !it.fallback,
        "the iteration itself converged, not the LU fallback"
    );
    let diff: f64 = p_lu.iter().zip(&p_it).map(|(a, b)| (a - b) * (a - b)).sum();
    let norm: f64 = p_lu.iter().map(|a| a * a).sum();
    let rel = (diff / norm).sqrt();
    assert!(
        rel < 1e-6,
        "relative difference {rel:e} ({} iterations, residual {:e})",
        it.iterations,
        it.residual
    );
    rel
}

#[test]
fn bicgstab_and_lu_agree_on_the_die_ppe() {
    let sys = system_after("die-swell", &["fluid.psi1=0"], 20);
    assert!(sys.info.dirichlet > 0 && sys.info.pinned.is_none());
    agree(&sys);
}

#[test]
fn bicgstab_and_lu_agree_on_the_closed_channel_ppe() {
    let sys = system_after("channel-second-order-coarse", &[], 20);
    assert!(sys.info.pinned.is_some());
    agree(&sys);
}

/// The multigrid-preconditioned BiCGSTAB at relative tolerance 1e-10.
fn amg_solver() -> AmgBicgstab {
    AmgBicgstab {
        tolerance: 1e-10,
        max_iterations: 5000,
        amg: AmgParams::default(),
    }
}

/// Multigrid-preconditioned BiCGSTAB and LU agree on both PPEs as Jacobi's BiCGSTAB does
/// (same acceptance as [`agree`]), so the preconditioner changes the path, not the answer.
#[test]
fn multigrid_bicgstab_and_lu_agree_on_the_die_and_channel_ppes() {
    for (scene, sets) in [
        ("die-swell", &["fluid.psi1=0"][..]),
        ("channel-second-order-coarse", &[][..]),
    ] {
        let sys = system_after(scene, sets, 20);
        assert!(
            sys.a.n > 1000,
            "{scene}: a system worth a hierarchy ({} unknowns)",
            sys.a.n
        );
        agree_with(&sys, &mut amg_solver());
    }
}

/// On the benchmark die's PPE (ISPH, ny = 20, Re = 10, C37's settings, step 30) one V-cycle a
/// preconditioner step cuts the iterations to the relative tolerance 1e-8 at least fivefold.
/// Measured: Jacobi 118, multigrid 6 (20-fold, 2 902 unknowns); on the ny = 10, 20 and 40 systems
/// written out of the runs, 49–187 against 7–10 (verification/BENCHMARKS.md). Five is a floor
/// well below that, so the test fails when the hierarchy stops coarsening (a one-level
/// "hierarchy" is Gauss–Seidel-preconditioned BiCGSTAB, about half Jacobi's count) while
/// leaving room for the step's matrix to change with the scene.
#[test]
fn multigrid_cuts_the_benchmark_die_iterations_fivefold() {
    let sys = system_after(
        "die-swell-benchmark",
        &[
            "solver.kind=isph",
            "fluid.viscosity=1",
            "forcing.initial_velocity=developed",
            "solver.ppe.density_invariance=0.1",
            "solver.ppe.divergence_time=scene-step",
        ],
        30,
    );
    let mut sys = sys;
    sys.abs_tolerance = 0.0;
    let solve = |solver: &mut dyn PressureSolver| {
        let mut p = vec![0.0; sys.a.n];
        let info = solver.solve(&sys, &mut p).unwrap();
        assert!(!info.fallback && info.residual < 1e-8, "{info:?}");
        info.iterations
    };
    let jacobi = solve(&mut Bicgstab {
        tolerance: 1e-8,
        max_iterations: 5000,
    });
    let multigrid = solve(&mut AmgBicgstab {
        tolerance: 1e-8,
        ..amg_solver()
    });
    assert!(
        multigrid >= 1 && 5 * multigrid <= jacobi,
        "Jacobi {jacobi}, multigrid {multigrid} iterations"
    );
}

/// The multigrid-preconditioned solve gives the same bits on one thread and on three (setup
/// and cycle by fixed chunks, coarsening serial).
#[test]
fn multigrid_bicgstab_is_bit_identical_across_thread_counts() {
    let sys = system_after("die-swell", &["fluid.psi1=0"], 20);
    assert!(
        sys.a.n > 2 * swellsph::krylov::CHUNK,
        "more than two smoother chunks ({} unknowns)",
        sys.a.n
    );
    let solve = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut p = vec![0.0; sys.a.n];
            let info = amg_solver().solve(&sys, &mut p).unwrap();
            (p, info.iterations)
        })
    };
    let (one, it_one) = solve(1);
    let (three, it_three) = solve(3);
    assert!(it_one > 0 && one.iter().any(|&v| v != 0.0));
    assert_eq!(it_one, it_three);
    assert!(
        one.iter()
            .zip(&three)
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "the same bits"
    );
}
