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
//! 40 × 40 (dx = 0.125 mm, h = 0.2 mm). The lagged bound does not depend on the step's viscous
//! factor `b = μKΔt/ρ` (the roots' product is α whatever b), so with K_max ∝ 1/h² the h² law
//! should hold exactly in the linear regime.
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
//!
//! # C20b — the semi-implicit Helmholtz treatment does not raise the bound (Ψ1 < 0)
//!
//! Source: physics.md §3.8, implication 3 (offer `(ρ − Ψ1∇²)Δv` beside the lagged term).
//! Goal: measure how far the semi-implicit treatment ([`swellsph::helmholtz`]) moves the
//! critical |Ψ1|. Theory: its step for a mode is `(ρ − |Ψ1|K_L) Δa = −ΔtμK_L a`, K_L the
//! symbol of the Laplacian (3.37) it solves with; that is the ill-posed continuum problem
//! itself, unstable once `|Ψ1|K_L > ρ(1 − b/2)` (beyond `1 − α < b/2` the step's factor passes
//! −1). The Laplacian's K_L,max is 5 times the gradient–divergence route's G², so the bound
//! should *drop* about fivefold, while for Ψ1 > 0 (`ρ + Ψ1K_L > 0` for every mode) the scheme is
//! stable where the lagged one (root product −α) is not.
//! Setup and parameters: as C20a, `solver.psi1_treatment = "semi-implicit"`, both lattices;
//! Ψ1 > 0 probed at 2ρ/K_max (lagged) and 50ρ/K_max (semi-implicit), K_max of C20a.
//! Acceptance: metric crit(semi-implicit)/crit(lagged) at 20 × 20; the claim that the treatment
//! raises the bound is refuted when it is ≤ 1. Further: on both lattices the semi-implicit
//! bound within 3 % of ρ(1 − b/2)/K_L,max (bisection 0.8 % plus the wall rows; dt, and with it
//! b, from the scene); the Ψ1 > 0 probes grow (lagged) and decay (semi-implicit). Default suite
//! (about two minutes on 2 cores: a sparse LU per step).

use crate::harness::Measurement;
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

fn scene(n: usize, psi1: f64, wall_velocity: &str, treatment: &str) -> Scene {
    let sets: Vec<String> = vec![
        format!("geometry.width={SIDE}"),
        format!("geometry.length={SIDE}"),
        format!("resolution.nx={n}"),
        format!("resolution.ny={n}"),
        format!("fluid.psi1={psi1}"),
        "fluid.psi2_ratio=0".into(),
        format!("solver.wall_velocity={wall_velocity}"),
        format!("solver.psi1_treatment={treatment}"),
    ];
    Scene::load("channel-second-order-coarse", &sets).expect("a valid scene")
}

/// Largest fluid speed after [`STEPS`] steps over the initial one (∞ if the guard stopped it),
/// the `DA/Dt` term lagged.
pub fn growth(n: usize, psi1: f64, wall_velocity: &str) -> f64 {
    growth_with(n, psi1, wall_velocity, "lagged")
}

/// [`growth`] with the `DA/Dt` term's treatment `treatment` (`"lagged"`, `"semi-implicit"`).
pub fn growth_with(n: usize, psi1: f64, wall_velocity: &str, treatment: &str) -> f64 {
    let scene = scene(n, psi1, wall_velocity, treatment);
    let d = scene.derived();
    let mut s = scene_solver(&scene, QuinticSpline, scene.second_order_fluid());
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
    let speed = |s: &swellsph::solver::Sph<_, _>| {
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
    estimate_of(n, false)
}

/// ρ/K_max of the gradient–divergence route (`laplacian` false: G(k)²) or of the Laplacian
/// (3.37) (`laplacian` true: `K_L(k) = 2 Σ_j V (1 − cos k y_j) |W'(r_j)|/r_j`), y-modes.
pub fn estimate_of(n: usize, laplacian: bool) -> f64 {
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
                    g += if laplacian {
                        2.0 * dx * dx * (1.0 - (k * y).cos()) * (-kernel.dw_dr(r, h)) / r
                    } else {
                        dx * dx * (k * y).sin() * kernel.dw_dr(r, h) * (-y) / r
                    };
                }
            }
        }
        k_max = k_max.max(if laplacian { g } else { g * g });
    }
    RHO / k_max
}

/// The critical |Ψ1| between the largest stable and the smallest growing value found by
/// bisection on a log scale in `[lo, hi]` (both ends checked); `None` if the bracket fails.
pub fn critical(n: usize, wall_velocity: &str, lo: f64, hi: f64) -> Option<(f64, f64)> {
    critical_with(n, wall_velocity, "lagged", lo, hi)
}

/// [`critical`] with the `DA/Dt` term's treatment `treatment`.
pub fn critical_with(
    n: usize,
    wall_velocity: &str,
    treatment: &str,
    lo: f64,
    hi: f64,
) -> Option<(f64, f64)> {
    let grows = |p: f64| growth_with(n, -p, wall_velocity, treatment) > 1.0;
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
    let (m20, m40, mz) = (geometric_mid(c20), geometric_mid(c40), geometric_mid(z20));
    let ratio = m20 / m40;
    let metric = (ratio / 4.0 - 1.0).abs();
    let mut m = Measurement::classify_at_most(metric, 0.05);
    m.detail(format!(
        "linear estimate ρ/K_max: {e20:.3e} Pa s² (20 × 20, h = 0.4 mm), {e40:.3e} (40 × 40, h = 0.2 mm); ratio {:.4}",
        e20 / e40
    ));
    let show = bracket;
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

/// The lagged critical |Ψ1| at 20 × 20 with the scene's wall velocities, shared by C20a and
/// C20b (computed once per harness run).
fn lagged_20() -> Option<(f64, f64)> {
    static CELL: std::sync::OnceLock<Option<(f64, f64)>> = std::sync::OnceLock::new();
    *CELL.get_or_init(|| {
        let e = estimate(20);
        critical(20, "extrapolate", e / 4.0, 2.0 * e)
    })
}

fn geometric_mid(c: Option<(f64, f64)>) -> f64 {
    c.map_or(f64::NAN, |(lo, hi)| (lo * hi).sqrt())
}

fn bracket(c: Option<(f64, f64)>) -> String {
    c.map_or("bracket failed".to_string(), |(lo, hi)| {
        format!("{lo:.4e} … {hi:.4e}")
    })
}

/// C20b: the semi-implicit treatment against the lagged one, on the lattices of C20a.
pub fn check_b() -> Measurement {
    let (l20, l40) = (estimate_of(20, true), estimate_of(40, true));
    let e20 = estimate(20);
    let semi = "semi-implicit";
    let ((s20, s40), (lagged, (pos_lagged, pos_semi))) = rayon::join(
        || {
            rayon::join(
                || critical_with(20, "extrapolate", semi, l20 / 4.0, 2.0 * l20),
                || critical_with(40, "extrapolate", semi, l40 / 4.0, 2.0 * l40),
            )
        },
        || {
            (
                lagged_20(),
                rayon::join(
                    || growth_with(20, 2.0 * e20, "extrapolate", "lagged"),
                    || growth_with(20, 50.0 * e20, "extrapolate", semi),
                ),
            )
        },
    );
    let (m20, m40, ml) = (
        geometric_mid(s20),
        geometric_mid(s40),
        geometric_mid(lagged),
    );
    let ratio = m20 / ml;
    // The semi-implicit step of a mode is `Δa = −b a/(1 − α)`, `b = μKΔt/ρ`, `α = |Ψ1|K/ρ`:
    // its factor passes −1 once `1 − α < b/2`, before the continuum threshold α = 1.
    let refined = |n: usize, l: f64| {
        let sc = scene(n, -l, "extrapolate", semi);
        let k = RHO / l;
        let b = sc.fluid.viscosity * k * sc.derived().dt / RHO;
        (b, l * (1.0 - 0.5 * b))
    };
    let ((b20, r20), (b40, r40)) = (refined(20, l20), refined(40, l40));
    let mut m = Measurement::at_most(ratio, 1.0, swellsph::register::Status::Refuted);
    m.detail(format!(
        "critical |Ψ1| (Ψ1 < 0), h = 0.4 mm: lagged {}, semi-implicit {}: ratio {ratio:.4}",
        bracket(lagged),
        bracket(s20)
    ));
    m.detail(format!(
        "semi-implicit: ρ/K_max of the Laplacian (3.37) {l20:.3e} (20 × 20), {l40:.3e} (40 × 40); measured {:.3} and {:.3} of it ({} at 40 × 40); ratio 20/40 {:.4}",
        m20 / l20,
        m40 / l40,
        bracket(s40),
        m20 / m40
    ));
    m.detail(format!(
        "semi-implicit, the step's own bound ρ(1 − b/2)/K_max: b = {b20:.4} → {r20:.4e} (20 × 20), b = {b40:.4} → {r40:.4e} (40 × 40; dt from the CFL bound, ∝ h, so b ∝ 1/h); measured/bound {:.4} and {:.4}",
        m20 / r20,
        m40 / r40
    ));
    m.detail(format!(
        "Ψ1 > 0: lagged at Ψ1 = +{:.3e} (2ρ/K_max of the gradient–divergence route): growth {pos_lagged:.3e}; semi-implicit at +{:.3e} (50ρ/K_max): {pos_semi:.3e}",
        2.0 * e20,
        50.0 * e20
    ));
    m.require(
        s20.is_some() && s40.is_some() && lagged.is_some(),
        "every bracket holds a stable lower and a growing upper end",
    );
    m.require(
        (m20 / r20 - 1.0).abs() <= 0.03 && (m40 / r40 - 1.0).abs() <= 0.03,
        "the semi-implicit bound is the step's ρ(1 − b/2)/K_max of the Laplacian within 3 % on both lattices",
    );
    m.require(
        pos_lagged > 1.0 && pos_semi < 1.0,
        "Ψ1 > 0: the lagged treatment grows at 2ρ/K_max, the semi-implicit one decays at 50ρ/K_max",
    );
    m
}
