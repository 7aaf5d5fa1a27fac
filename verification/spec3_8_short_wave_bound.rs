//! # C20a — the lagged Ψ1 DA/Dt term is unstable to short waves above |Ψ1| = ρ/K_max ∝ ρh²
//!
//! Source: physics.md §3.8 (R): the second-order fluid with Ψ1 < 0 (thesis sign) is linearly
//! ill-posed (Dunn & Fosdick 1974). About rest, a shear mode `v_x = a(t) e^{iky}` obeys
//! `(ρ + Ψ1 K) ȧ = −μ K a`, K the symbol of the discrete operator that carries the Ψ1 term;
//! with DA/Dt lagged, `aⁿ⁺¹ − aⁿ = −b aⁿ + α (aⁿ − aⁿ⁻¹)`, `α = |Ψ1|K/ρ`, whose roots have
//! product α: unstable once `|Ψ1| > ρ/K_max`. The lattice's largest K grows like 1/h², so the
//! bound shrinks like ρh²: refinement makes it worse. This is the mechanism physics.md gives for
//! the thesis's "upper De bounds" (§4.4.5, claim C20).
//!
//! Goal: show that grid-scale noise decays for Ψ1 = 0 and grows above a critical |Ψ1|, measure
//! that critical value at two resolutions, and compare it with the linear estimate.
//!
//! Setup: a periodic square channel L = H = 5 mm (walls at y = 0, H, wall particles as every
//! channel scene) of the second-order fluid Ab (ρ = 1000 kg/m³, μ = 10 Pa s, Ψ2 = 0), WSPH
//! Case 3 (the thesis's route: ε from the gradient (3.16), its divergence by (3.18)), at rest
//! without body force, plus grid-scale noise: every fluid row gets its own `v_x`, uniform in
//! ±1 µm/s (SplitMix64, seed 8), so the perturbation is divergence-free and leaves the pressure
//! at rest. After 400 steps at the scene's dt the run *grows* when its largest fluid speed is
//! above the initial one (or the run guard stopped it). The critical |Ψ1| is found by bisection
//! on a log scale, from a bracket [ρ/(4K_max), 2ρ/K_max] checked at both ends, 8 halvings
//! (bracket ratio 8^(1/256): 0.8 %). Two lattices: 20 × 20 (dx = 0.25 mm, h = 0.4 mm) and
//! 40 × 40 (dx = 0.125 mm, h = 0.2 mm); the dt of the viscous bound scales with h², so
//! `b = μKΔt/ρ` is the same on both and the h² law should hold exactly in the linear regime.
//!
//! Prediction: K_max = max over k of G(k)², G(k) = Σ_j V sin(k y_j) W'(r_j) (−y_j)/r_j, the
//! symbol of the gradient (3.16) (and of the divergence (3.18)) for `e^{iky}` on the square
//! lattice, quintic kernel; k scanned over (0, π/dx] in 400 steps. (The pure y-mode is the
//! largest over all 2D wave vectors here; checked with physics.md's `hadamard.py`.)
//!
//! Parameters: `channel-second-order-coarse` with geometry 5 mm × 5 mm, nx = ny = 20 or 40,
//! ψ2_ratio = 0; the scene's wall velocities (extrapolated) and, for the constant, zero wall
//! velocities.
//!
//! Acceptance: primary metric |crit(h)/crit(h/2) / 4 − 1| ≤ 0.05: the h² law within twice the
//! bisection precision plus the different mode sets a 20- and a 40-row channel hold (a law in h
//! or h³ would give 2 or 8). Further: Ψ1 = 0 decays on both lattices; with zero wall
//! velocities the 20 × 20 bound is within 10 % of ρ/K_max (the estimate neglects the step's
//! viscous factor b and the wall rows; measured, the bound moves by 2 % between dt and dt/4).
//! The bound with the scene's extrapolated wall velocities is reported: a mode at the walls,
//! where the mirrored ghost velocities steepen the gradient, goes unstable first.

use crate::harness::Measurement;
use swellsph::constitutive::SecondOrderFluid;
use swellsph::kernel::{Kernel, QuinticSpline};
use swellsph::lattice::SplitMix64;
use swellsph::particles::Kind;
use swellsph::run::scene_solver;
use swellsph::scene::Scene;

/// Channel height and length \[m\].
const SIDE: f64 = 5e-3;
/// Steps per run.
const STEPS: usize = 400;
/// Noise amplitude \[m/s\].
const AMPLITUDE: f64 = 1e-6;
/// ρ \[kg/m³\].
const RHO: f64 = 1000.0;

fn scene(n: usize, psi1: f64, wall_velocity: &str) -> Scene {
    let sets: Vec<String> = vec![
        format!("geometry.width={SIDE}"),
        format!("geometry.length={SIDE}"),
        format!("resolution.nx={n}"),
        format!("resolution.ny={n}"),
        format!("fluid.psi1={psi1}"),
        "fluid.psi2_ratio=0".into(),
        format!("solver.wall_velocity={wall_velocity}"),
    ];
    Scene::load("channel-second-order-coarse", &sets).expect("a valid scene")
}

/// Largest fluid speed after [`STEPS`] steps over the initial one (∞ if the guard stopped it).
pub fn growth(n: usize, psi1: f64, wall_velocity: &str) -> f64 {
    let scene = scene(n, psi1, wall_velocity);
    let d = scene.derived();
    let law = SecondOrderFluid {
        mu: scene.fluid.viscosity,
        psi1: scene.fluid.psi1,
        psi2: scene.psi2(),
        form: scene.fluid.form,
    };
    let mut s = scene_solver(&scene, QuinticSpline, law);
    s.params.body_force.x = 0.0;
    let mut rng = SplitMix64::new(8);
    let rows: Vec<f64> = (0..n)
        .map(|_| AMPLITUDE * (2.0 * rng.next_f64() - 1.0))
        .collect();
    for i in 0..s.particles.len() {
        if s.particles.kind[i] == Kind::Fluid {
            let row = ((s.particles.x[i].y / d.dy).floor() as usize).min(n - 1);
            s.particles.v[i].x = rows[row];
        }
    }
    let speed = |s: &swellsph::solver::Sph<_, _, _>| {
        (0..s.particles.len())
            .filter(|&i| s.particles.kind[i] == Kind::Fluid)
            .map(|i| s.particles.v[i].norm())
            .fold(0.0, f64::max)
    };
    let v0 = speed(&s);
    for _ in 0..STEPS {
        if s.step(d.dt).is_err() {
            return f64::INFINITY;
        }
    }
    speed(&s) / v0
}

/// The linear estimate ρ/K_max on the `n × n` lattice (see the header).
pub fn estimate(n: usize) -> f64 {
    let dx = SIDE / n as f64;
    let h = 1.6 * dx;
    let kernel = QuinticSpline;
    let reach = kernel.support() * h;
    let m = (reach / dx).ceil() as i64 + 1;
    let mut k_max: f64 = 0.0;
    for q in 1..=400 {
        let k = q as f64 * std::f64::consts::PI / dx / 400.0;
        let mut g = 0.0;
        for a in -m..=m {
            for b in -m..=m {
                let (x, y) = (a as f64 * dx, b as f64 * dx);
                let r = (x * x + y * y).sqrt();
                if r > 0.0 && r < reach {
                    g += dx * dx * (k * y).sin() * kernel.dw_dr(r, h) * (-y) / r;
                }
            }
        }
        k_max = k_max.max(g * g);
    }
    RHO / k_max
}

/// The critical |Ψ1| between the largest stable and the smallest growing value found by
/// bisection on a log scale in `[lo, hi]` (both ends checked); `None` if the bracket fails.
pub fn critical(n: usize, wall_velocity: &str, lo: f64, hi: f64) -> Option<(f64, f64)> {
    let grows = |p: f64| growth(n, -p, wall_velocity) > 1.0;
    if grows(lo) || !grows(hi) {
        return None;
    }
    let (mut lo, mut hi) = (lo, hi);
    for _ in 0..8 {
        let mid = (lo * hi).sqrt();
        if grows(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some((lo, hi))
}

pub fn check() -> Measurement {
    let (e20, e40) = (estimate(20), estimate(40));
    let ((d20, d40), ((c20, c40), z20)) = rayon::join(
        || {
            (
                growth(20, 0.0, "extrapolate"),
                growth(40, 0.0, "extrapolate"),
            )
        },
        || {
            rayon::join(
                || {
                    rayon::join(
                        || critical(20, "extrapolate", e20 / 4.0, 2.0 * e20),
                        || critical(40, "extrapolate", e40 / 4.0, 2.0 * e40),
                    )
                },
                || critical(20, "zero", e20 / 4.0, 2.0 * e20),
            )
        },
    );
    let mid = |c: Option<(f64, f64)>| c.map_or(f64::NAN, |(lo, hi)| (lo * hi).sqrt());
    let (m20, m40, mz) = (mid(c20), mid(c40), mid(z20));
    let ratio = m20 / m40;
    let metric = (ratio / 4.0 - 1.0).abs();
    let mut m = Measurement::classify_at_most(metric, 0.05);
    m.detail(format!(
        "linear estimate ρ/K_max: {e20:.3e} Pa s² (20 × 20, h = 0.4 mm), {e40:.3e} (40 × 40, h = 0.2 mm); ratio {:.4}",
        e20 / e40
    ));
    let show = |c: Option<(f64, f64)>| {
        c.map_or("bracket failed".to_string(), |(lo, hi)| {
            format!("{lo:.4e} … {hi:.4e}")
        })
    };
    m.detail(format!(
        "critical |Ψ1|, extrapolated wall velocities: 20 × 20 {} ({:.3} of the estimate), 40 × 40 {} ({:.3}); ratio {ratio:.4} (h² law: 4)",
        show(c20),
        m20 / e20,
        show(c40),
        m40 / e40
    ));
    m.detail(format!(
        "critical |Ψ1|, zero wall velocities, 20 × 20: {} ({:.3} of the estimate)",
        show(z20),
        mz / e20
    ));
    m.detail(format!(
        "Ψ1 = 0: largest speed after {STEPS} steps / initial = {d20:.3e} (20 × 20), {d40:.3e} (40 × 40)"
    ));
    m.require(
        c20.is_some() && c40.is_some() && z20.is_some(),
        "every bracket holds a stable lower and a growing upper end",
    );
    m.require(d20 < 1.0 && d40 < 1.0, "the noise decays for Ψ1 = 0");
    m.require(
        (mz / e20 - 1.0).abs() <= 0.1,
        "with zero wall velocities the bound is within 10 % of ρ/K_max",
    );
    m
}
