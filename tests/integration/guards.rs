//! The run guard stops a run at the first step that breaks one of its bounds and says which
//! particle, which field and what value. Each guard is provoked on its own in a
//! small closed channel (20 × 10 fluid particles at 1 mm, quintic, c = 100 m/s, dt = 0.125 h/c).

use nalgebra::Vector2;
use swellsph::fluid::Newtonian;
use swellsph::kernel::QuinticSpline;
use swellsph::particles::Kind;
use swellsph::scene::WallVelocity;
use swellsph::solver::{Instability, Sph};

use crate::common;

fn channel(max_density_deviation: f64) -> Sph<QuinticSpline, Newtonian> {
    let mut params = common::channel_params(100.0, Vector2::zeros(), 3, WallVelocity::Extrapolate);
    params.max_density_deviation = max_density_deviation;
    common::closed_channel(Newtonian { mu: 1.0 }, params)
}

const DT: f64 = 0.125 * 1.6e-3 / 100.0;

/// The first fluid particle of the middle row, away from the walls.
fn middle(s: &Sph<QuinticSpline, Newtonian>) -> usize {
    let p = &s.particles;
    (0..p.len())
        .find(|&i| p.kind[i] == Kind::Fluid && (p.x[i].y - 5e-3).abs() < 0.6e-3)
        .unwrap()
}

fn field_of(e: &Instability) -> (&'static str, usize, f64) {
    match e {
        Instability::Field {
            field,
            particle,
            value,
            ..
        } => (*field, *particle, *value),
        other => panic!("expected a field instability, got {other}"),
    }
}

#[test]
fn a_sound_channel_passes_the_guard() {
    // The reference for the tests below: the same channel at rest runs without a stop.
    let mut s = channel(0.2);
    for _ in 0..20 {
        s.step(DT).expect("a channel at rest is sound");
    }
}

#[test]
fn a_particle_faster_than_the_step_allows_stops_the_run_with_its_courant_number() {
    // v = 10 c: Courant number Δt (c + |v|)/h = 0.125 · 11 = 1.375 > 1. The density bound is
    // lifted so that the Courant guard is the one that answers.
    let mut s = channel(1e9);
    let i = middle(&s);
    s.particles.v[i] = Vector2::new(1000.0, 0.0);
    let e = s.step(DT).expect_err("the guard stops the run");
    let (field, particle, value) = field_of(&e);
    assert_eq!(field, "Courant number", "{e}");
    assert_eq!(particle, i, "{e}");
    assert!(value > 1.0 && value < 1.5, "{e}");
    assert!(e.to_string().contains("CFL"), "{e}");
}

#[test]
fn a_fluid_particle_outside_the_escape_box_stops_the_run() {
    let mut s = channel(0.2);
    let (lo, hi) = s.escape_box();
    // The box: the particles' bounding box widened by half its larger side (0.02 m).
    assert!(lo.y < -0.009 && hi.y > 0.019, "{lo:?} {hi:?}");
    let i = middle(&s);
    s.particles.x[i].y = hi.y + 1e-3;
    let e = s.step(DT).expect_err("the guard stops the run");
    let (field, particle, value) = field_of(&e);
    assert_eq!(field, "distance outside the escape box", "{e}");
    assert_eq!(particle, i, "{e}");
    // 1 mm beyond the box, less what the particle moved in one step.
    assert!((value - 1e-3).abs() < 1e-4, "{e}");
}

#[test]
fn a_density_beyond_its_bound_stops_the_run() {
    // One particle 5 % denser than ρ0 against a bound of 1 %.
    let mut s = channel(0.01);
    let i = middle(&s);
    s.particles.rho[i] = 1000.0 * 1.05;
    let e = s.step(DT).expect_err("the guard stops the run");
    let (field, particle, _) = field_of(&e);
    assert_eq!(field, "density", "{e}");
    assert_eq!(particle, i, "{e}");
}

#[test]
fn a_nan_velocity_stops_the_run() {
    let mut s = channel(0.2);
    let i = middle(&s);
    s.particles.v[i].x = f64::NAN;
    let e = s.step(DT).expect_err("the guard stops the run");
    // The first particle the guard finds with a non-finite value: the particle itself
    // ("velocity") or a neighbour of lower index whose density the NaN reached ("density").
    let (field, _, value) = field_of(&e);
    assert!(field == "velocity" || field == "density", "{e}");
    assert!(value.is_nan(), "{e}");
}
