//! A scene computes only what it needs: the step pipeline assembled from the scene; and a run
//! does not depend on the thread count.

use nalgebra::Vector2;
use swellsph::fluid::{ConstitutiveLaw, Form, Newtonian, SecondOrderFluid};
use swellsph::kernel::QuinticSpline;
use swellsph::scene::WallVelocity;
use swellsph::solver::Sph;

use crate::common;

fn solver<C: ConstitutiveLaw>(
    law: C,
    case: u8,
    wall_velocity: WallVelocity,
) -> Sph<QuinticSpline, C> {
    let params = common::channel_params(100.0, Vector2::new(1.0, 0.0), case, wall_velocity);
    common::closed_channel(law, params)
}

/// `f()` on a pool of `threads` threads.
fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

const NEWTONIAN: Newtonian = Newtonian { mu: 1.0 };
const SECOND_ORDER: SecondOrderFluid = SecondOrderFluid {
    mu: 10.0,
    psi1: -1e-4,
    psi2: -1e-5,
    form: Form::Ab,
};

#[test]
fn newtonian_case_3_runs_no_stress_pass() {
    let s = solver(NEWTONIAN, 3, WallVelocity::Extrapolate);
    assert_eq!(
        s.pipeline(),
        [
            "predictor",
            "neighbours",
            "pressure",
            "wall-velocity",
            "momentum",
            "continuity+xsph",
            "corrector"
        ]
    );
}

#[test]
fn thesis_walls_need_no_wall_velocity_pass() {
    assert!(!solver(NEWTONIAN, 3, WallVelocity::Zero)
        .pipeline()
        .contains(&"wall-velocity"));
}

#[test]
fn elastic_laws_add_the_stress_pass_and_case_4_replaces_it() {
    assert!(solver(SECOND_ORDER, 3, WallVelocity::Extrapolate)
        .pipeline()
        .contains(&"stress"));
    let c4 = solver(SECOND_ORDER, 4, WallVelocity::Extrapolate).pipeline();
    assert!(!c4.contains(&"stress") && c4.contains(&"expanded-divergence"));
    // Cases 1 and 2 differentiate the whole T by (3.18), so even a Newtonian law needs the pass.
    assert!(solver(NEWTONIAN, 2, WallVelocity::Extrapolate)
        .pipeline()
        .contains(&"stress"));
}

#[test]
fn the_pass_timers_time_the_pipeline_and_nothing_else() {
    // The bench's time shares come from these timers: every timed pass is a pass of the
    // pipeline, in step order, and together they take no longer than the steps did.
    for (wall_velocity, law_elastic) in [
        (WallVelocity::Extrapolate, true),
        (WallVelocity::Zero, false),
    ] {
        fn timed_run<C: ConstitutiveLaw>(
            law: C,
            wall_velocity: WallVelocity,
        ) -> (Vec<&'static str>, swellsph::solver::PassTimes, f64) {
            let mut s = solver(law, 3, wall_velocity);
            let t = std::time::Instant::now();
            for _ in 0..10 {
                s.step(1e-5).unwrap();
            }
            (
                s.pipeline(),
                s.pass_times.clone(),
                t.elapsed().as_secs_f64(),
            )
        }
        let (pipeline, times, elapsed) = if law_elastic {
            timed_run(SECOND_ORDER, wall_velocity)
        } else {
            timed_run(NEWTONIAN, wall_velocity)
        };
        let timed: Vec<&str> = times.nonzero().iter().map(|(p, _)| *p).collect();
        let in_pipeline: Vec<&str> = pipeline
            .iter()
            .copied()
            .filter(|p| timed.contains(p))
            .collect();
        assert_eq!(
            timed, in_pipeline,
            "timed passes {timed:?} vs pipeline {pipeline:?}"
        );
        assert!(timed.contains(&"neighbours") && timed.contains(&"momentum"));
        assert_eq!(timed.contains(&"stress"), law_elastic);
        assert_eq!(
            timed.contains(&"wall-velocity"),
            wall_velocity != WallVelocity::Zero
        );
        assert!(
            times.total() <= elapsed,
            "{} s of passes in {elapsed} s",
            times.total()
        );
    }
}

#[test]
fn a_run_is_the_same_with_one_and_two_threads() {
    let run = || {
        let mut s = solver(SECOND_ORDER, 3, WallVelocity::Extrapolate);
        for _ in 0..20 {
            s.step(1e-5).unwrap();
        }
        (
            s.particles.x.clone(),
            s.particles.v.clone(),
            s.particles.rho.clone(),
        )
    };
    assert_eq!(on_threads(1, run), on_threads(2, run));
}

fn isph<C: ConstitutiveLaw>(law: C) -> Sph<QuinticSpline, C> {
    use swellsph::ppe::Bicgstab;
    use swellsph::solver::Projection;
    let pressure = Box::new(Bicgstab {
        tolerance: 1e-10,
        max_iterations: 1000,
    });
    solver(law, 3, WallVelocity::Extrapolate).with_projection(Projection::new(pressure, 0.0))
}

#[test]
fn isph_replaces_the_equation_of_state_by_the_projection() {
    assert_eq!(
        isph(NEWTONIAN).pipeline(),
        [
            "predictor",
            "neighbours",
            "wall-velocity",
            "momentum",
            "projection",
            "continuity+xsph",
            "corrector"
        ]
    );
}

#[test]
fn an_isph_run_is_the_same_with_one_and_two_threads() {
    let run = || {
        let mut s = isph(SECOND_ORDER);
        for _ in 0..10 {
            s.step(1e-4).unwrap();
        }
        let last = s.last_projection().expect("a projection each step");
        (
            s.particles.x.clone(),
            s.particles.v.clone(),
            s.particles.p.clone(),
            last.solve.iterations,
        )
    };
    let (one, two) = (on_threads(1, run), on_threads(2, run));
    assert!(one.3 > 0, "the solves iterate");
    assert_eq!(one, two);
}
