//! The WSPH options of the benchmark die: the density diffusion of δ-SPH
//! (`solver.density_diffusion`) and the full-stress viscous term (`solver.viscous_term`), each
//! against a slow all-pairs reference of its formula and on a case where it must change nothing.

use crate::common;

use nalgebra::{Matrix2, Vector2};
use swellsph::fluid::Newtonian;
use swellsph::kernel::{Kernel, QuinticSpline};
use swellsph::methods::{DensityDiffusionForm, ViscousTerm, WallVelocity};
use swellsph::neighbours::Domain;
use swellsph::particles::{Kind, Particles};
use swellsph::solver::{Sph, SphParams};

const RHO0: f64 = 1000.0;
const DX: f64 = 1e-3;

/// A closed channel 40 × 24 at 1 mm (periodic over 0.04 m), at rest, ρ = ρ0(1 + a sin kx) in the
/// fluid; one step of `dt` = 1e-12 s, so that the density rate of the step is that of the initial
/// state (the velocities it creates, about c²ka·dt ≈ 1e-10 m/s, change it by 2e-7 of itself).
fn density_rates(delta: f64, a: f64, k: f64) -> (Vec<f64>, Particles) {
    density_rates_with(delta, DensityDiffusionForm::MolteniColagrossi, a, k)
}

/// [`density_rates`] with the diffusion's pair term `form`.
fn density_rates_with(
    delta: f64,
    form: DensityDiffusionForm,
    a: f64,
    k: f64,
) -> (Vec<f64>, Particles) {
    let mut params = common::channel_params(30.0, Vector2::zeros(), 3, WallVelocity::Extrapolate);
    params.density_diffusion = delta;
    params.density_diffusion_form = form;
    let particles = Particles::channel(40, 24, DX, DX, 5, RHO0);
    let mut s = Sph::new(
        QuinticSpline,
        Newtonian { mu: 1.0 },
        params,
        Domain::periodic_x(0.0, 0.04),
        particles,
    );
    let mut state = s.state();
    for i in 0..state.particles.len() {
        if state.particles.kind[i] == Kind::Fluid {
            state.particles.rho[i] = RHO0 * (1.0 + a * (k * state.particles.x[i].x).sin());
        }
    }
    s.restore(state).unwrap();
    let initial = s.particles.clone();
    s.step(1e-12).unwrap();
    (s.state().drho, initial)
}

/// The symbol of the Laplacian (3.37) on the square lattice for `sin kx`: `2 Σ V (cos(k x_j) − 1)|F|`
/// over the lattice points within the support (the all-pairs reference).
fn lattice_laplacian_symbol(k: f64, h: f64) -> f64 {
    let kernel = QuinticSpline;
    let reach = (kernel.support() * h / DX).ceil() as i64;
    let mut sum = 0.0;
    for a in -reach..=reach {
        for b in -reach..=reach {
            let x = Vector2::new(a as f64 * DX, b as f64 * DX);
            let r = x.norm();
            if r > 0.0 && r < kernel.support() * h {
                sum += 2.0 * DX * DX * ((k * x.x).cos() - 1.0) * (-kernel.f(r, h));
            }
        }
    }
    sum
}

/// Source: Molteni & Colagrossi (2009), the density diffusion of δ-SPH, `∂ρ/∂t += δ h c ∇²ρ` with
/// ∇² the Laplacian (3.37) over the fluid neighbours.
/// Goal: the continuity pass adds exactly that, and nothing when δ = 0.
/// Setup: the channel of [`density_rates`], a = 1e-3, k = 2π/0.04 m (kh = 0.25), δ = 0.1, c = 30 m/s,
/// h = 1.6 mm; the rows farther than the support (3h = 4.8 mm) from either wall, where the lattice is
/// complete.
/// Acceptance: the rate equals the all-pairs sum `δ h c Σ_j (m_j/ρ_j)(ρ_j − ρ_i)(−2F_ij)` to 1e-6
/// of the amplitude `δ h c |λ| ρ0 a` (the step's own velocities change it by about 2e-7), and
/// `δ h c λ ρ0 a sin kx` (λ the lattice symbol) to 3a of it (the volumes m/ρ_j differ from DX² by a);
/// λ is within 3 % of −k² (the Laplacian's truncation error, O((kh)²) ≈ 6 % times a kernel moment
/// below 1/2); δ = 0: the rate is below 1e-6 of that amplitude.
#[test]
fn density_diffusion_adds_delta_h_c_times_the_laplacian_of_the_density() {
    let (a, k, delta, c, h) = (1e-3, 2.0 * std::f64::consts::PI / 0.04, 0.1, 30.0, 1.6e-3);
    let lambda = lattice_laplacian_symbol(k, h);
    assert!(
        (lambda / (-k * k) - 1.0).abs() < 0.03,
        "the lattice Laplacian of sin kx: λ/(−k²) = {}",
        lambda / (-k * k)
    );
    let amplitude = delta * h * c * lambda.abs() * RHO0 * a;
    let (rates, particles) = density_rates(delta, a, k);
    let (off, _) = density_rates(0.0, a, k);
    let interior = |i: usize| {
        let y = particles.x[i].y;
        particles.kind[i] == Kind::Fluid && y > 3.0 * h && y < 0.024 - 3.0 * h
    };
    // The all-pairs reference of the sum with the particles' own volumes m/ρ_j (which differ from
    // DX² by a, so the symbol's prediction holds to about a = 1e-3 of the amplitude only).
    let kernel = QuinticSpline;
    let reference = |i: usize| {
        let mut sum = 0.0;
        for j in 0..particles.len() {
            let mut x_ij = particles.x[i] - particles.x[j];
            x_ij.x -= 0.04 * (x_ij.x / 0.04).round();
            let r = x_ij.norm();
            if j != i && particles.kind[j] == Kind::Fluid && r < kernel.support() * h {
                let (rho_i, rho_j) = (particles.rho[i], particles.rho[j]);
                sum += particles.mass[j] / rho_j * (rho_j - rho_i) * (-2.0 * kernel.f(r, h));
            }
        }
        delta * h * c * sum
    };
    let mut checked = 0;
    for i in (0..particles.len()).filter(|&i| interior(i)) {
        let symbol = delta * h * c * lambda * RHO0 * a * (k * particles.x[i].x).sin();
        assert!(
            (rates[i] - reference(i)).abs() < 1e-6 * amplitude,
            "particle {i}: rate {} against the reference {}",
            rates[i],
            reference(i)
        );
        assert!(
            (rates[i] - symbol).abs() < 3.0 * a * amplitude,
            "particle {i}: rate {} against δhcλρ0 a sin kx = {symbol}",
            rates[i]
        );
        assert!(off[i].abs() < 1e-6 * amplitude, "δ = 0: rate {}", off[i]);
        checked += 1;
    }
    assert_eq!(checked, 40 * 14, "the interior rows y = 5.5 … 18.5 mm");
}

/// The all-pairs reference of Antuono's pair term on `particles` (fluid neighbours only, the
/// channel periodic over 0.04 m): `⟨∇ρ⟩^L_i = B⁻ᵀ Σ_j V_j (ρ_j − ρ_i)∇W_ij` with
/// `B = Σ_j V_j x_ji ⊗ ∇W_ij`, then `δ h c Σ_j V_j [2(ρ_j − ρ_i)(−F_ij) − (g_i + g_j)·∇W_ij]`.
fn antuono_reference(
    particles: &Particles,
    delta: f64,
    c: f64,
    h: f64,
    period: Option<f64>,
) -> Vec<f64> {
    let kernel = QuinticSpline;
    let n = particles.len();
    let pairs = |i: usize| {
        (0..n).filter_map(move |j| {
            let mut x_ij = particles.x[i] - particles.x[j];
            if let Some(p) = period {
                x_ij.x -= p * (x_ij.x / p).round();
            }
            let r = x_ij.norm();
            (j != i && particles.kind[j] == Kind::Fluid && r < kernel.support() * h)
                .then(|| (j, x_ij, kernel.f(r, h)))
        })
    };
    let rho = &particles.rho;
    let volume = |j: usize| particles.mass[j] / rho[j];
    let g: Vec<Vector2<f64>> = (0..n)
        .map(|i| {
            if particles.kind[i] != Kind::Fluid {
                return Vector2::zeros();
            }
            let (mut acc, mut b) = (Vector2::zeros(), Matrix2::zeros());
            for (j, x_ij, f) in pairs(i) {
                acc += x_ij * f * (rho[j] - rho[i]) * volume(j);
                b += (-x_ij) * (x_ij * f).transpose() * volume(j);
            }
            assert!(
                b.determinant() > 0.04,
                "particle {i}: det B = {}",
                b.determinant()
            );
            b.try_inverse().unwrap().transpose() * acc
        })
        .collect();
    (0..n)
        .map(|i| {
            if particles.kind[i] != Kind::Fluid {
                return 0.0;
            }
            let mut sum = 0.0;
            for (j, x_ij, f) in pairs(i) {
                sum +=
                    volume(j) * ((rho[j] - rho[i]) * (-2.0 * f) - (g[i] + g[j]).dot(&(x_ij * f)));
            }
            delta * h * c * sum
        })
        .collect()
}

/// Source: Antuono et al. (2010), δ-SPH's diffusion with the renormalised density gradients,
/// `ψ_ij = 2(ρ_j − ρ_i)x_ji/|x_ij|² − (⟨∇ρ⟩^L_i + ⟨∇ρ⟩^L_j)` (`solver.density_diffusion_form =
/// "antuono"`).
/// Goal: the continuity pass adds that sum (all-pairs reference), and in the interior it is a
/// weaker, higher-order diffusion than Molteni & Colagrossi's Laplacian.
/// Setup: [`density_rates`]' channel, a = 1e-3, k = 2π/0.04 m (kh = 0.25), δ = 0.1, c = 30 m/s;
/// the interior rows (farther than the support from either wall).
/// Acceptance: the rate equals the reference to 1e-6 of the amplitude `δ h c k² ρ0 a` (the step's
/// own velocities change it by about 2e-7 of it, as in the Laplacian's test); its largest interior
/// value is at most a fifth of the Laplacian form's (the correction removes `∇²ρ` to
/// O((kh)²) ≈ 6 %, times kernel moments of order one) and at least 1e-4 of it (the form does act).
#[test]
fn antuono_diffusion_is_its_all_pairs_sum_and_weaker_than_the_laplacian_inside() {
    let (a, k, delta, c, h) = (1e-3, 2.0 * std::f64::consts::PI / 0.04, 0.1, 30.0, 1.6e-3);
    let amplitude = delta * h * c * k * k * RHO0 * a;
    let (rates, particles) = density_rates_with(delta, DensityDiffusionForm::Antuono, a, k);
    let (laplacian, _) = density_rates(delta, a, k);
    let reference = antuono_reference(&particles, delta, c, h, Some(0.04));
    let interior = |i: usize| {
        let y = particles.x[i].y;
        particles.kind[i] == Kind::Fluid && y > 3.0 * h && y < 0.024 - 3.0 * h
    };
    let (mut largest, mut largest_laplacian, mut checked) = (0.0_f64, 0.0_f64, 0);
    for i in (0..particles.len()).filter(|&i| interior(i)) {
        assert!(
            (rates[i] - reference[i]).abs() < 1e-6 * amplitude,
            "particle {i}: rate {} against the reference {}",
            rates[i],
            reference[i]
        );
        largest = largest.max(rates[i].abs());
        largest_laplacian = largest_laplacian.max(laplacian[i].abs());
        checked += 1;
    }
    assert_eq!(checked, 40 * 14, "the interior rows y = 5.5 … 18.5 mm");
    assert!(
        largest <= 0.2 * largest_laplacian && largest >= 1e-4 * largest_laplacian,
        "largest interior rate {largest} against the Laplacian form's {largest_laplacian}"
    );
}

/// A free slab of fluid (no walls), 40 × 30 at 1 mm, at rest, with the density `rho(x)`.
fn free_slab(rho: impl Fn(Vector2<f64>) -> f64) -> Particles {
    let mut particles = Particles::default();
    for a in 0..40 {
        for b in 0..30 {
            let x = Vector2::new((a as f64 + 0.5) * DX, (b as f64 + 0.5) * DX);
            particles.push(x, RHO0 * DX * DX, rho(x), Kind::Fluid);
        }
    }
    particles
}

/// One step of 1e-12 s of `particles` (open domain, Newtonian `mu`): the solver after it and the
/// particles before it.
fn one_step(
    params: SphParams,
    mu: f64,
    particles: Particles,
) -> (Sph<QuinticSpline, Newtonian>, Particles) {
    let mut s = Sph::new(
        QuinticSpline,
        Newtonian { mu },
        params,
        Domain::open(),
        particles,
    );
    let initial = s.particles.clone();
    s.step(1e-12).unwrap();
    (s, initial)
}

/// [`free_slab`] with the density `rho(x)`; the density rates of one step of 1e-12 s with
/// δ-SPH's `form` (δ = 0.1, c = 30 m/s).
fn slab_density_rates(
    form: DensityDiffusionForm,
    rho: impl Fn(Vector2<f64>) -> f64,
) -> (Vec<f64>, Particles) {
    let mut params = common::channel_params(30.0, Vector2::zeros(), 3, WallVelocity::Extrapolate);
    params.density_diffusion = 0.1;
    params.density_diffusion_form = form;
    let (s, initial) = one_step(params, 1.0, free_slab(rho));
    (s.state().drho, initial)
}

/// Source: Antuono et al. (2010): the correction makes the diffusion vanish for a linear density
/// field; Molteni & Colagrossi's Laplacian does so only where the support is complete.
/// Goal: at a free surface (a slab without walls) the Laplacian form diffuses a linear density
/// field and the Antuono form does not.
/// Setup: [`slab_density_rates`] with ρ = ρ0 (1 + b y/0.03 m), b = 1e-3, at rest (a hydrostatic-like
/// layer): the continuity sum is zero, only the diffusion acts.
/// Acceptance: scale `S = δ c ρ0 b / 0.03 m` (δ h c times the gradient over h, the order of a
/// half-truncated Laplacian sum). Antuono: every particle's rate below 1e-6 S (the renormalised
/// gradient is exact for linear fields up to rounding, the step's own velocities move it by less);
/// Laplacian: below b·S farther than the support from every edge (complete support: the Laplacian
/// of a linear field is zero, and the volumes m/ρ_j = V(1 − b y/0.03 m) add a term of relative
/// order b; measured 1.1e-4 S), and at least S/10 in the top and bottom rows.
#[test]
fn antuono_diffusion_leaves_a_linear_density_at_a_free_surface_and_the_laplacian_does_not() {
    let b = 1e-3;
    let rho = |x: Vector2<f64>| RHO0 * (1.0 + b * x.y / 0.03);
    let scale = 0.1 * 30.0 * RHO0 * b / 0.03;
    let (antuono, particles) = slab_density_rates(DensityDiffusionForm::Antuono, rho);
    let (laplacian, _) = slab_density_rates(DensityDiffusionForm::MolteniColagrossi, rho);
    let support = QuinticSpline.support() * 1.6e-3;
    let (mut edge_min, mut edges, mut inner) = (f64::INFINITY, 0, 0);
    for i in 0..particles.len() {
        let x = particles.x[i];
        assert!(
            antuono[i].abs() < 1e-6 * scale,
            "Antuono, particle {i} at {x:?}: {}",
            antuono[i]
        );
        let d = x.x.min(0.04 - x.x).min(x.y).min(0.03 - x.y);
        if d > support {
            assert!(
                laplacian[i].abs() < b * scale,
                "Laplacian inside, at {x:?}: {}",
                laplacian[i]
            );
            inner += 1;
        }
        if (x.y < DX || x.y > 0.03 - DX) && x.x > support && x.x < 0.04 - support {
            edge_min = edge_min.min(laplacian[i].abs());
            edges += 1;
        }
    }
    assert!(
        inner > 0 && edges > 0,
        "{inner} inner and {edges} edge particles"
    );
    assert!(
        edge_min >= 0.1 * scale,
        "the Laplacian form at the top and bottom rows: {edge_min}, scale {scale}"
    );
}

/// [`free_slab`] at ρ0 in the linear flow `v = G x`: the accelerations of one step.
fn slab_accelerations(term: ViscousTerm, g: Matrix2<f64>) -> (Vec<Vector2<f64>>, Particles) {
    let mut params = common::channel_params(30.0, Vector2::zeros(), 3, WallVelocity::Extrapolate);
    params.viscous_term = term;
    let mut particles = free_slab(|_| RHO0);
    let centre = Vector2::new(0.02, 0.015);
    for i in 0..particles.len() {
        particles.v[i] = g * (particles.x[i] - centre);
    }
    let (s, initial) = one_step(params, MU, particles);
    (s.state().acc, initial)
}

const MU: f64 = 10.0;

/// Source: the traction of a Newtonian fluid, `∇·(μ(L + Lᵀ))`; `solver.viscous_term = "full-stress"`
/// adds `∇·(μLᵀ)` by the product form (3.18) to the Laplacian (3.37).
/// Goal: the added acceleration is that sum (all-pairs reference), it is nonzero where the support
/// is truncated (the slab's edges) and vanishes in the interior, where `∇·(μLᵀ) = μ∇(∇·v) = 0`.
/// Setup: [`slab_accelerations`] with the traceless `G = [[0.3, 1], [0.2, −0.3]]` s⁻¹ (shear and
/// extension), μ = 10 Pa s, one step of 1e-12 s (positions and velocities move by 1e-15 of themselves).
/// Interior: farther than 6h from every edge (two supports: the particle's neighbours' own L must be
/// complete).
/// Acceptance: difference of the two runs' accelerations equal to the reference to 1e-9 of the largest
/// (rounding of sums of about 100 terms); interior particles below
/// 1e-9 of it; the largest at least μ|G|/(ρ h) / 10 (the order of a truncated sum).
#[test]
fn the_full_stress_term_is_the_product_form_divergence_of_mu_l_transposed() {
    let g = Matrix2::new(0.3, 1.0, 0.2, -0.3);
    let (lap, particles) = slab_accelerations(ViscousTerm::Laplacian, g);
    let (full, _) = slab_accelerations(ViscousTerm::FullStress, g);
    let (kernel, h, n) = (QuinticSpline, 1.6e-3, particles.len());
    let x = &particles.x;
    let volume = DX * DX;
    // L_i = Σ V_j (v_j − v_i) ⊗ ∇W (3.16), then Σ m_j (μLᵀ_i/ρ² + μLᵀ_j/ρ²) ∇W.
    let l: Vec<Matrix2<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .filter(|&j| j != i)
                .map(|j| {
                    (particles.v[j] - particles.v[i])
                        * kernel.grad_w(x[i] - x[j], h).transpose()
                        * volume
                })
                .sum()
        })
        .collect();
    let reference: Vec<Vector2<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .filter(|&j| j != i)
                .map(|j| {
                    (l[i].transpose() + l[j].transpose()) * MU / (RHO0 * RHO0)
                        * kernel.grad_w(x[i] - x[j], h)
                        * (RHO0 * volume)
                })
                .sum()
        })
        .collect();
    let largest = reference.iter().map(|a| a.norm()).fold(0.0, f64::max);
    assert!(
        largest > MU * g.norm() / (RHO0 * h) / 10.0,
        "the edges feel it: {largest}"
    );
    let inside = |x: Vector2<f64>| {
        x.x > 6.0 * h && x.x < 0.040 - 6.0 * h && x.y > 6.0 * h && x.y < 0.030 - 6.0 * h
    };
    let mut interior = 0;
    for i in 0..n {
        let added = full[i] - lap[i];
        assert!(
            (added - reference[i]).norm() < 1e-9 * largest,
            "particle {i} at {:?}: added {added:?}, reference {:?}",
            x[i],
            reference[i]
        );
        if inside(x[i]) {
            assert!(
                added.norm() < 1e-9 * largest,
                "interior particle {i}: {added:?}"
            );
            interior += 1;
        }
    }
    assert!(interior > 0, "the slab has an interior");
}

/// Goal: in channel flow (rectilinear, `∇·v = 0`, invariant along x) the full-stress term adds
/// nothing: the flow is the Laplacian's to rounding. Setup: the closed channel of the fixture under
/// 2 N/kg, 300 steps of 2e-6 s from rest. Acceptance: velocities equal to 1e-7 of the largest: the
/// term is a sum of pairs that cancel exactly but for rounding, whose level the Laplacian run itself
/// shows in its transverse velocity (|v_y| up to 1.5e-8 of the largest, measured); the flow has
/// started (largest > 0) and the full-stress run has its stress pass.
#[test]
fn the_full_stress_term_changes_nothing_in_channel_flow() {
    let run = |term| {
        let mut params =
            common::channel_params(50.0, Vector2::new(2.0, 0.0), 3, WallVelocity::Extrapolate);
        params.viscous_term = term;
        let mut s = common::closed_channel(Newtonian { mu: 1.0 }, params);
        for _ in 0..300 {
            s.step(2e-6).unwrap();
        }
        (s.particles.v.clone(), s.pipeline().contains(&"stress"))
    };
    let (lap, lap_stress) = run(ViscousTerm::Laplacian);
    let (full, full_stress) = run(ViscousTerm::FullStress);
    assert!(!lap_stress && full_stress);
    let largest = lap.iter().map(|v| v.norm()).fold(0.0, f64::max);
    assert!(largest > 0.0);
    for (a, b) in lap.iter().zip(&full) {
        assert!((a - b).norm() < 1e-7 * largest, "{a:?} vs {b:?}");
    }
}
