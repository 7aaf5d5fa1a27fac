//! A scene computes only what it needs: the step pipeline assembled from the scene.

use nalgebra::Vector2;
use swellsph::constitutive::{Form, Lagged, Newtonian, SecondOrderFluid};
use swellsph::kernel::QuinticSpline;
use swellsph::neighbours::Domain;
use swellsph::particles::Particles;
use swellsph::scene::WallVelocity;
use swellsph::wsph::{Wsph, WsphParams};

fn params(case: u8, wall_velocity: WallVelocity) -> WsphParams {
    WsphParams {
        h: 1.6e-3,
        c: 100.0,
        rho0: 1000.0,
        p0: 0.0,
        body_force: Vector2::new(1.0, 0.0),
        xsph_epsilon: 0.5,
        wall_velocity,
        case,
        max_density_deviation: 0.2,
        deviatoric_gradient: true,
    }
}

fn particles() -> Particles {
    Particles::channel(20, 10, 1e-3, 1e-3, 5, 1000.0)
}

#[test]
fn newtonian_case_3_runs_no_stress_pass() {
    let s = Wsph::new(
        QuinticSpline,
        Newtonian { mu: 1.0 },
        Lagged,
        params(3, WallVelocity::Extrapolate),
        Domain::periodic_x(0.0, 0.02),
        particles(),
    );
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
    let s = Wsph::new(
        QuinticSpline,
        Newtonian { mu: 1.0 },
        Lagged,
        params(3, WallVelocity::Zero),
        Domain::periodic_x(0.0, 0.02),
        particles(),
    );
    assert!(!s.pipeline().contains(&"wall-velocity"));
}

#[test]
fn elastic_laws_add_the_stress_pass_and_case_4_replaces_it() {
    let law = SecondOrderFluid {
        mu: 10.0,
        psi1: -1e-3,
        psi2: -1e-4,
        form: Form::Ab,
    };
    let c3 = Wsph::new(
        QuinticSpline,
        law,
        Lagged,
        params(3, WallVelocity::Extrapolate),
        Domain::periodic_x(0.0, 0.02),
        particles(),
    );
    assert!(c3.pipeline().contains(&"stress"));
    let c4 = Wsph::new(
        QuinticSpline,
        law,
        Lagged,
        params(4, WallVelocity::Extrapolate),
        Domain::periodic_x(0.0, 0.02),
        particles(),
    );
    assert!(!c4.pipeline().contains(&"stress") && c4.pipeline().contains(&"expanded-divergence"));
    // Cases 1 and 2 differentiate the whole T by (3.18), so even a Newtonian law needs the pass.
    let c2 = Wsph::new(
        QuinticSpline,
        Newtonian { mu: 1.0 },
        Lagged,
        params(2, WallVelocity::Extrapolate),
        Domain::periodic_x(0.0, 0.02),
        particles(),
    );
    assert!(c2.pipeline().contains(&"stress"));
}

#[test]
fn a_run_is_the_same_with_one_and_two_threads() {
    let law = SecondOrderFluid {
        mu: 10.0,
        psi1: -1e-4,
        psi2: -1e-5,
        form: Form::Ab,
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut s = Wsph::new(
                    QuinticSpline,
                    law,
                    Lagged,
                    params(3, WallVelocity::Extrapolate),
                    Domain::periodic_x(0.0, 0.02),
                    particles(),
                );
                for _ in 0..20 {
                    s.step(1e-5).unwrap();
                }
                (
                    s.particles.x.clone(),
                    s.particles.v.clone(),
                    s.particles.rho.clone(),
                )
            })
    };
    assert_eq!(run(1), run(2));
}
