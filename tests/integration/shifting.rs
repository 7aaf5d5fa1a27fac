//! Particle shifting (`solver.shifting`, [`swellsph::solver::Shifting`]): nothing moves on a regular
//! lattice, a displaced particle is moved by the formula's shift (all-pairs reference) back towards
//! its site, a particle pushed into a wall is moved back out, and a flat free surface does not move
//! along its normal.

use crate::common;

use nalgebra::Vector2;
use swellsph::fluid::Newtonian;
use swellsph::kernel::{Kernel, QuinticSpline};
use swellsph::methods::WallVelocity;
use swellsph::neighbours::Domain;
use swellsph::particles::{Kind, Particles};
use swellsph::solver::{Shifting, Sph, SphParams};

const RHO0: f64 = 1000.0;
const DX: f64 = 1e-3;
const H: f64 = 1.6e-3;
/// One step of 1e-9 s from rest: the fluid's own motion in it (pressure from the displaced
/// particle's density, about c²·1e-2/h ≈ 1e4 m/s² times Δt²) moves particles by about 1e-14 m,
/// 1e-6 of the shift below.
const DT: f64 = 1e-9;
/// `A` and `U` chosen so that the shift of one step is measurable: D = A h U Δt = 1.6e-9 m².
const SHIFTING: Shifting = Shifting {
    coefficient: 4.0,
    reference_velocity: 250.0,
    spacing: DX,
};

fn params(free_surface: Option<f64>) -> SphParams {
    let mut p = common::channel_params(30.0, Vector2::zeros(), 3, WallVelocity::Extrapolate);
    p.shifting = Some(SHIFTING);
    p.free_surface = free_surface;
    p
}

/// The shift of the formula at particle `i` by an all-pairs sum over `particles` (open domain).
fn reference_shift(particles: &Particles, i: usize) -> Vector2<f64> {
    let kernel = QuinticSpline;
    let w_dx = kernel.w(DX, H);
    let mut g = Vector2::zeros();
    for j in 0..particles.len() {
        let x_ij = particles.x[i] - particles.x[j];
        let r = x_ij.norm();
        if j != i && r < kernel.support() * H {
            let v_j = particles.mass[j] / particles.rho[j];
            g += kernel.grad_w(x_ij, H) * v_j * (1.0 + 0.2 * (kernel.w(r, H) / w_dx).powi(4));
        }
    }
    -g * (SHIFTING.coefficient * H * SHIFTING.reference_velocity * DT)
}

fn one_step(particles: Particles, params: SphParams, domain: Domain) -> Particles {
    let mut s = Sph::new(
        QuinticSpline,
        Newtonian { mu: 1.0 },
        params,
        domain,
        particles,
    );
    s.step(DT).unwrap();
    s.particles.clone()
}

/// Goal: the shift is zero where the particles are regular, including next to walls (whose
/// particles continue the lattice), so a flow without disorder is not disturbed.
/// Setup: the closed channel fixture (20 × 10 at 1 mm, five wall rows) at rest, one step.
/// Acceptance: every fluid particle within 1e-18 m of its site (rounding of the sums; the shift of a
/// 0.1 Δx displacement below is about 1e-7 m).
#[test]
fn a_regular_lattice_does_not_move() {
    let particles = Particles::channel(20, 10, DX, DX, 5, RHO0);
    let after = one_step(
        particles.clone(),
        params(None),
        Domain::periodic_x(0.0, 0.02),
    );
    for i in 0..particles.len() {
        let moved = (after.x[i] - particles.x[i]).norm();
        assert!(moved < 1e-18, "particle {i} moved {moved} m");
    }
}

/// Goal: a particle off its site is shifted by the formula (all-pairs reference), back towards the
/// site; a particle pushed into the wall rows is shifted back towards the fluid.
/// Setup: the channel fixture at rest; one interior particle displaced by 0.2 Δx in x, one next to
/// the lower wall displaced by 0.3 Δx down (into the first wall row's reach); one step.
/// Acceptance: both shifts equal the reference to 1e-6 (the fluid's own motion in the step, above);
/// the interior one points back (−x), the wall one up (+y); both are larger than 1e-9 m (not vacuous).
#[test]
fn a_displaced_particle_is_shifted_back() {
    let mut particles = Particles::channel(20, 10, DX, DX, 5, RHO0);
    let site = |x: f64, y: f64| {
        (0..particles.len())
            .find(|&i| (particles.x[i] - Vector2::new(x, y)).norm() < 1e-9)
            .unwrap()
    };
    let (inner, low) = (site(0.0105, 0.0045), site(0.0055, 0.0005));
    particles.x[inner].x += 0.2 * DX;
    particles.x[low].y -= 0.3 * DX;
    assert_eq!(particles.kind[inner], Kind::Fluid);
    // The reference in an open domain: the displaced particles are far from the periodic seam.
    let expected = [
        reference_shift(&particles, inner),
        reference_shift(&particles, low),
    ];
    let after = one_step(
        particles.clone(),
        params(None),
        Domain::periodic_x(0.0, 0.02),
    );
    for (k, &i) in [inner, low].iter().enumerate() {
        let shift = after.x[i] - particles.x[i];
        assert!(
            (shift - expected[k]).norm() < 1e-6 * expected[k].norm(),
            "particle {i}: shift {shift:?}, reference {:?}",
            expected[k]
        );
        assert!(shift.norm() > 1e-9, "particle {i}: {shift:?}");
    }
    assert!((after.x[inner] - particles.x[inner]).x < 0.0);
    assert!((after.x[low] - particles.x[low]).y > 0.0);
}

/// Goal: the free-surface correction keeps a flat surface in place: without it the top rows, whose
/// supports are truncated, would be shifted outwards by −D∇C.
/// Setup: a free slab of 30 × 12 fluid particles at 1 mm (no walls), free-surface detection with the
/// die's threshold; one step.
/// Acceptance: every particle of the top row moves along y by less than 1e-6 of the shift the
/// uncorrected formula gives it (reference), which is outwards and larger than 1e-9 m.
#[test]
fn a_flat_free_surface_does_not_move_along_its_normal() {
    let mut particles = Particles::default();
    for a in 0..30 {
        for b in 0..12 {
            let x = Vector2::new((a as f64 + 0.5) * DX, (b as f64 + 0.5) * DX);
            particles.push(x, RHO0 * DX * DX, RHO0, Kind::Fluid);
        }
    }
    let top: Vec<usize> = (0..particles.len())
        .filter(|&i| {
            particles.x[i].y > 0.011 && particles.x[i].x > 0.005 && particles.x[i].x < 0.025
        })
        .collect();
    assert_eq!(top.len(), 20);
    let after = one_step(
        particles.clone(),
        params(Some(swellsph::free_surface::DEFAULT_THRESHOLD)),
        Domain::open(),
    );
    for &i in &top {
        let raw = reference_shift(&particles, i);
        assert!(raw.y > 1e-9, "the uncorrected shift points out: {raw:?}");
        let moved = after.x[i].y - particles.x[i].y;
        assert!(
            moved.abs() < 1e-6 * raw.y,
            "particle {i}: moved {moved} m along the normal"
        );
    }
}
