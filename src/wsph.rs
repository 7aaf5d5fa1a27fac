//! Weakly compressible SPH (thesis §3.5, physics.md §5.1).
//!
//! One step `n → n+1` of the leapfrog predictor–corrector, in this order:
//! 1. predictor: `x^{n+½} = xⁿ + ½Δt v̂ⁿ` (fluid), `ρ^{n+½} = ρⁿ + ½Δt kⁿ` (all);
//! 2. neighbour lists at `x^{n+½}`;
//! 3. pressure from the EOS `p = p0 + c²(ρ − ρ0)`;
//! 4. boundary velocities for the viscous and velocity-gradient sums: zero (thesis); mirrored,
//!    `v_b = −v(q_b)` with `v(q_b)` interpolated (linear MLS) at the reflection `q_b` of the
//!    boundary particle across its wall; or extrapolated (default) by the no-slip quadratic fit
//!    of [`extrapolate_no_slip`] around `q_b`;
//! 5. elastic stress (elastic laws, or Cases 1–2): `L = Σ V_j (v_j − v_i) ⊗ ∇W` (3.16), made
//!    traceless when `deviatoric_gradient` is set (`L − ½ tr L I`), `A = L + Lᵀ`, `DA/Dt` by the rate scheme, `ε = T(L, DA/Dt) − μA`;
//! 6. momentum (fluid): Case 3: `a = −(1/ρ)∇p (3.16) + (μ/ρ)∇²v (3.37) + (1/ρ)∇·ε (3.18) + F`;
//!    Case 2: `−(1/ρ)∇p (3.16) + (1/ρ)∇·(μA + ε) (3.18) + F`; Case 1: `(1/ρ)∇·(−pI + μA + ε) (3.18) + F`;
//!    Case 4: `−(1/ρ)∇p (3.16) + (1/ρ)∇·T + F` with `∇·T` expanded by the chain rule from `L` (3.16)
//!    and the Hessians of v (3.36) in one loop (see `expanded_divergence_pass`);
//! 7. `v^{n+1} = vⁿ + Δt a` (fluid; boundary particles keep v = 0);
//! 8. corrector: `k^{n+1} = ρ Σ V_j (v_i − v_j)·∇W` (continuity, all particles) and the XSPH velocity
//!    `v̂ = v − ε_X Σ_j (v_i − v_j) W_ij / Σ_j W_ij` (self term in the denominator), both from
//!    `v^{n+1}` at `x^{n+½}`; then `x^{n+1} = x^{n+½} + ½Δt v̂^{n+1}`, `ρ^{n+1} = ρ^{n+½} + ½Δt k^{n+1}`.
//!
//! Every pass writes per-particle results only, so the state after a step is the same whatever
//! the thread count.

use crate::constitutive::{ConstitutiveLaw, RateScheme};
use crate::kernel::Kernel;
use crate::neighbours::{CellList, Domain, NeighbourError, NeighbourList};
use crate::operators::{
    div_over_rho_at, for_each_particle, gradient_at, laplacian_at, second_derivative_at,
    PointNeighbourhood, SphContext,
};
use crate::particles::{Kind, Particles};
use crate::scene::WallVelocity;
use nalgebra::{Matrix2, Vector2};
use rayon::prelude::*;

/// `m − ½ tr(m) I` when `traceless`, else `m`: the projection of `deviatoric_gradient`.
#[inline(always)]
fn deviatoric_if(traceless: bool, m: Matrix2<f64>) -> Matrix2<f64> {
    if traceless {
        m - Matrix2::identity() * (0.5 * m.trace())
    } else {
        m
    }
}

thread_local! {
    /// Per-thread candidate buffer for the boundary-velocity fits (no allocation per particle).
    static SCRATCH: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Numerical parameters of a WSPH run (derived from the scene).
#[derive(Clone, Debug, PartialEq)]
pub struct WsphParams {
    /// Smoothing length \[m\].
    pub h: f64,
    /// Sound speed \[m/s\].
    pub c: f64,
    /// Reference density \[kg/m³\].
    pub rho0: f64,
    /// Background pressure \[Pa\].
    pub p0: f64,
    /// Body force on fluid particles \[N/kg\].
    pub body_force: Vector2<f64>,
    /// XSPH coefficient.
    pub xsph_epsilon: f64,
    /// Boundary velocity treatment.
    pub wall_velocity: WallVelocity,
    /// Stress-divergence Case (1, 2 or 3).
    pub case: u8,
    /// Guard: largest allowed |ρ − ρ0|/ρ0.
    pub max_density_deviation: f64,
    /// Evaluate the elastic stress from the deviatoric velocity gradient `L − ½ tr(L) I`.
    pub deviatoric_gradient: bool,
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Instability {
    /// A field became NaN or infinite, or left its allowed range.
    #[error("step {step}, t = {time:.6e} s: particle {particle}: {field} = {value:e} ({why})")]
    Field {
        /// Step number (1-based) that produced the value.
        step: usize,
        /// Time after the step \[s\].
        time: f64,
        /// Particle index.
        particle: usize,
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What is wrong.
        why: &'static str,
    },
    /// The neighbour search failed (e.g. a particle far outside the flow).
    #[error("step {step}: neighbour search: {source}")]
    Neighbours {
        /// Step number.
        step: usize,
        /// The search error.
        source: NeighbourError,
    },
}

/// The WSPH solver: particles, workspace, and the three seams (kernel, law, rate scheme).
#[derive(Debug)]
pub struct Wsph<K: Kernel, C: ConstitutiveLaw, R: RateScheme> {
    /// Kernel.
    pub kernel: K,
    /// Constitutive law.
    pub law: C,
    /// Rate scheme for DA/Dt.
    pub rate: R,
    /// Parameters.
    pub params: WsphParams,
    /// Topology.
    pub domain: Domain,
    /// Particle state.
    pub particles: Particles,
    /// Simulated time \[s\].
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Pair interactions evaluated so far (neighbour-list entries × passes), for benchmarks.
    pub pair_visits: u64,
    max_density_deviation_seen: f64,
    cells: CellList,
    neighbours: NeighbourList,
    /// XSPH velocity v̂ (fluid; zero for boundary particles).
    v_hat: Vec<Vector2<f64>>,
    /// Density rate k = Dρ/Dt.
    drho: Vec<f64>,
    /// Velocities seen by viscous and gradient sums (boundary: per `wall_velocity`).
    v_eff: Vec<Vector2<f64>>,
    /// A = L + Lᵀ of the last elastic pass (the lagged scheme's Aⁿ⁻¹).
    a_prev: Vec<Matrix2<f64>>,
    /// Elastic stress ε (Case 3) or the full divergence argument (Cases 1, 2).
    stress: Vec<Matrix2<f64>>,
    /// Elastic stress ε of the last pass, for output.
    eps: Vec<Matrix2<f64>>,
    acc: Vec<Vector2<f64>>,
    /// Case 4: `∇·T` at each fluid particle from the expanded form.
    div_t: Vec<Vector2<f64>>,
    /// Case 4: `∂_x A`, `∂_y A` of the last pass (the lagged scheme's previous values).
    grad_a_prev: Vec<[Matrix2<f64>; 2]>,
    /// Case 4: velocity components as scalar fields, for the Hessians (3.36).
    vx: Vec<f64>,
    vy: Vec<f64>,
}

impl<K: Kernel, C: ConstitutiveLaw, R: RateScheme> Wsph<K, C, R> {
    /// A solver over `particles` at t = 0 (particles at rest unless set otherwise).
    pub fn new(
        kernel: K,
        law: C,
        rate: R,
        params: WsphParams,
        domain: Domain,
        particles: Particles,
    ) -> Self {
        let n = particles.len();
        Wsph {
            kernel,
            law,
            rate,
            params,
            domain,
            particles,
            time: 0.0,
            steps: 0,
            pair_visits: 0,
            max_density_deviation_seen: 0.0,
            cells: CellList::new(),
            neighbours: NeighbourList::new(),
            v_hat: vec![Vector2::zeros(); n],
            drho: vec![0.0; n],
            v_eff: vec![Vector2::zeros(); n],
            a_prev: vec![Matrix2::zeros(); n],
            stress: vec![Matrix2::zeros(); n],
            eps: vec![Matrix2::zeros(); n],
            acc: vec![Vector2::zeros(); n],
            div_t: vec![Vector2::zeros(); n],
            grad_a_prev: vec![[Matrix2::zeros(); 2]; n],
            vx: vec![0.0; n],
            vy: vec![0.0; n],
        }
    }

    /// Whether the step needs the stress pass (elastic law, or Cases 1–2, which differentiate
    /// T by (3.18)). Case 4 replaces it by the expanded-divergence pass.
    pub fn needs_stress_pass(&self) -> bool {
        (self.law.is_elastic() && self.params.case != 4)
            || self.params.case == 1
            || self.params.case == 2
    }

    /// The passes one step runs, in order (what the scene needs and nothing else).
    pub fn pipeline(&self) -> Vec<&'static str> {
        let mut p = vec!["predictor", "neighbours", "pressure"];
        if self.params.wall_velocity != WallVelocity::Zero {
            p.push("wall-velocity");
        }
        if self.needs_stress_pass() {
            p.push("stress");
        }
        if self.params.case == 4 {
            p.push("expanded-divergence");
        }
        p.extend(["momentum", "continuity+xsph", "corrector"]);
        p
    }

    /// Elastic stress ε of the last step (zero for a Newtonian law).
    pub fn elastic_stress(&self) -> &[Matrix2<f64>] {
        &self.eps
    }

    /// Neighbour lists of the last step.
    pub fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Operator context over the current state and neighbour lists.
    pub fn ctx(&self) -> SphContext<'_, K> {
        self.particles
            .ctx(self.kernel, self.params.h, self.domain, &self.neighbours)
    }

    /// Velocity gradient `L_i` at particle `i` from the velocities the sums see (for observers).
    pub fn velocity_gradient_at(&self, i: usize) -> Matrix2<f64> {
        gradient_at(&self.ctx(), i, &self.v_eff)
    }

    /// Neighbour search at the current positions.
    pub fn update_neighbours(&mut self) -> Result<(), NeighbourError> {
        let radius = self.kernel.support() * self.params.h;
        self.cells.search(
            &self.particles.x,
            radius,
            &self.domain,
            &mut self.neighbours,
        )
    }

    /// Advances by `dt` \[s\].
    pub fn step(&mut self, dt: f64) -> Result<(), Instability> {
        let step = self.steps + 1;
        let half = 0.5 * dt;
        // 1. predictor
        self.drift(half);
        // 2. neighbours
        self.update_neighbours()
            .map_err(|source| Instability::Neighbours { step, source })?;
        let pairs = self.neighbours.pair_count() as u64;
        // 3. pressure
        let (c2, rho0, p0) = (
            self.params.c * self.params.c,
            self.params.rho0,
            self.params.p0,
        );
        self.particles
            .p
            .par_iter_mut()
            .zip(self.particles.rho.par_iter())
            .for_each(|(p, &rho)| *p = p0 + c2 * (rho - rho0));
        // 4. boundary velocities
        self.boundary_velocities();
        // 5. stresses
        if self.needs_stress_pass() {
            self.stress_pass(dt);
            self.pair_visits += pairs;
        }
        if self.params.case == 4 {
            self.expanded_divergence_pass(dt);
            self.pair_visits += 3 * pairs;
        }
        // 6–7. momentum and velocity
        self.momentum();
        self.pair_visits += pairs
            * match self.params.case {
                3 => 3,
                4 => 1,
                _ => 2,
            };
        let body = self.params.body_force;
        {
            let kind = &self.particles.kind;
            let acc = &self.acc;
            self.particles
                .v
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, v)| {
                    if kind[i] == Kind::Fluid {
                        *v += (acc[i] + body) * dt;
                    }
                });
        }
        // 8. corrector
        self.continuity_and_xsph();
        self.pair_visits += pairs;
        self.drift(half);
        self.time += dt;
        self.steps = step;
        self.guard()
    }

    /// Half drift: fluid positions with v̂, all densities with k.
    fn drift(&mut self, half: f64) {
        let domain = self.domain;
        let p = &mut self.particles;
        let (kind, v_hat, drho) = (&p.kind, &self.v_hat, &self.drho);
        p.x.par_iter_mut().enumerate().for_each(|(i, x)| {
            if kind[i] == Kind::Fluid {
                *x += v_hat[i] * half;
                domain.wrap(x);
            }
        });
        p.rho
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, r)| *r += drho[i] * half);
    }

    fn boundary_velocities(&mut self) {
        let (kind, v, x, mirror) = (
            &self.particles.kind,
            &self.particles.v,
            &self.particles.x,
            &self.particles.mirror,
        );
        let mode = self.params.wall_velocity;
        let (kernel, h, domain, cells) = (self.kernel, self.params.h, self.domain, &self.cells);
        for_each_particle(&mut self.v_eff, |i| {
            if kind[i] == Kind::Fluid || mode == WallVelocity::Zero {
                return v[i];
            }
            let q = mirror[i];
            SCRATCH.with(|buf| {
                let mut candidates = buf.borrow_mut();
                cells.neighbours_of_point_into(x, &domain, q, &mut candidates);
                let near = PointNeighbourhood {
                    kernel,
                    h,
                    domain,
                    x,
                    q,
                    candidates: &candidates,
                };
                let keep = |j: usize| kind[j] == Kind::Fluid;
                let ghost = if mode == WallVelocity::Mirror {
                    // v_b = −v(q_b), v interpolated (linear MLS) from the fluid at the reflection
                    // q_b of the boundary particle across its wall.
                    near.interpolate_linear(keep, v).map(|vq| -vq)
                } else {
                    // The no-slip quadratic fit around q_b, evaluated at the boundary particle.
                    let half = (q - x[i]) * 0.5;
                    let d = half.norm();
                    near.extrapolate_no_slip(x[i] + half, half / d, keep, v, -d)
                };
                ghost.unwrap_or_else(Vector2::zeros)
            })
        });
    }

    fn stress_pass(&mut self, dt: f64) {
        let ctx = self
            .particles
            .ctx(self.kernel, self.params.h, self.domain, &self.neighbours);
        let (law, rate, case, v_eff, p) = (
            self.law,
            self.rate,
            self.params.case,
            &self.v_eff,
            &self.particles.p,
        );
        let traceless = self.params.deviatoric_gradient;
        let mu = law.viscosity();
        self.stress
            .par_iter_mut()
            .zip(self.eps.par_iter_mut())
            .zip(self.a_prev.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((s, e), a_prev))| {
                let l = deviatoric_if(traceless, gradient_at(&ctx, i, v_eff));
                let a = l + l.transpose();
                let eps = if law.is_elastic() {
                    law.elastic_stress(&l, &rate.rate(&a, a_prev, dt))
                } else {
                    Matrix2::zeros()
                };
                *a_prev = a;
                *e = eps;
                *s = match case {
                    1 => eps + a * mu - Matrix2::identity() * p[i],
                    2 => eps + a * mu,
                    _ => eps,
                };
            });
    }

    /// Case 4 (thesis §4.4.2, the expanded (4.8)/(4.9)): `∇·T` in a single loop at each fluid
    /// particle from `L` (3.16) and the Hessians of `v_x`, `v_y` (3.36), by the chain rule:
    /// `(∇·T)_a = Σ_j ∂_j T_aj` with `∂_j T = T'(L, R)[∂_j L, ∂_j R]`, where `(∂_j L)_ab = ∂_j∂_b v_a`
    /// and `∂_j R` is the rate scheme applied to `∂_j A`. Every law here is at most quadratic in
    /// `(L, R)`, so the directional derivative is exactly the central difference
    /// `(T(L + G, R + S) − T(L − G, R − S))/2`, for any law and form.
    fn expanded_divergence_pass(&mut self, dt: f64) {
        for (i, v) in self.v_eff.iter().enumerate() {
            self.vx[i] = v.x;
            self.vy[i] = v.y;
        }
        let ctx = self
            .particles
            .ctx(self.kernel, self.params.h, self.domain, &self.neighbours);
        let (law, rate, kind, v_eff, vx, vy) = (
            self.law,
            self.rate,
            &self.particles.kind,
            &self.v_eff,
            &self.vx,
            &self.vy,
        );
        let traceless = self.params.deviatoric_gradient;
        let mu = law.viscosity();
        let dev = |m| deviatoric_if(traceless, m);
        self.div_t
            .par_iter_mut()
            .zip(self.eps.par_iter_mut())
            .zip(self.a_prev.par_iter_mut())
            .zip(self.grad_a_prev.par_iter_mut())
            .enumerate()
            .for_each(|(i, (((d, e), a_prev), ga_prev))| {
                if kind[i] != Kind::Fluid {
                    *d = Vector2::zeros();
                    return;
                }
                let l = dev(gradient_at(&ctx, i, v_eff));
                let a = l + l.transpose();
                let r = rate.rate(&a, a_prev, dt);
                let (hx, hy) = (
                    second_derivative_at(&ctx, i, vx),
                    second_derivative_at(&ctx, i, vy),
                );
                let mut div = Vector2::zeros();
                for j in 0..2 {
                    let g = dev(Matrix2::new(hx[(j, 0)], hx[(j, 1)], hy[(j, 0)], hy[(j, 1)]));
                    let ga = g + g.transpose();
                    let sr = rate.rate(&ga, &ga_prev[j], dt);
                    let dt_j = (law.extra_stress(&(l + g), &(r + sr))
                        - law.extra_stress(&(l - g), &(r - sr)))
                        * 0.5;
                    div += dt_j.column(j);
                    ga_prev[j] = ga;
                }
                *d = div;
                *e = law.extra_stress(&l, &r) - a * mu;
                *a_prev = a;
            });
    }

    fn momentum(&mut self) {
        let ctx = self
            .particles
            .ctx(self.kernel, self.params.h, self.domain, &self.neighbours);
        let (kind, p, rho, v_eff, stress, div_t) = (
            &self.particles.kind,
            &self.particles.p,
            &self.particles.rho,
            &self.v_eff,
            &self.stress,
            &self.div_t,
        );
        let mu = self.law.viscosity();
        let case = self.params.case;
        let with_stress = self.needs_stress_pass();
        for_each_particle(&mut self.acc, |i| {
            if kind[i] != Kind::Fluid {
                return Vector2::zeros();
            }
            let div = if with_stress {
                div_over_rho_at(&ctx, i, stress)
            } else {
                Vector2::zeros()
            };
            match case {
                1 => div,
                2 => div - gradient_at(&ctx, i, p) / rho[i],
                4 => (div_t[i] - gradient_at(&ctx, i, p)) / rho[i],
                _ => {
                    div - gradient_at(&ctx, i, p) / rho[i]
                        + laplacian_at(&ctx, i, v_eff) * (mu / rho[i])
                }
            }
        });
    }

    fn continuity_and_xsph(&mut self) {
        let ctx = self
            .particles
            .ctx(self.kernel, self.params.h, self.domain, &self.neighbours);
        let (kind, v) = (&self.particles.kind, &self.particles.v);
        let eps_x = self.params.xsph_epsilon;
        let w0 = self.kernel.w(0.0, self.params.h);
        self.drho
            .par_iter_mut()
            .zip(self.v_hat.par_iter_mut())
            .enumerate()
            .for_each(|(i, (k, vh))| {
                let v_i = v[i];
                let (mut div, mut smooth, mut wsum) = (0.0, Vector2::zeros(), w0);
                let x_i = ctx.x[i];
                for &j in ctx.neighbours.of(i) {
                    let j = j as usize;
                    let x_ij = ctx.domain.x_ij(x_i, ctx.x[j]);
                    let r = x_ij.norm();
                    if r == 0.0 {
                        continue;
                    }
                    let v_ij = v_i - v[j];
                    let grad_w_ij = x_ij * (ctx.kernel.dw_dr(r, ctx.h) / r);
                    div += ctx.volume(j) * v_ij.dot(&grad_w_ij);
                    let w = ctx.kernel.w(r, ctx.h);
                    smooth += v_ij * w;
                    wsum += w;
                }
                *k = ctx.rho[i] * div;
                *vh = if kind[i] == Kind::Fluid {
                    v_i - smooth * (eps_x / wsum)
                } else {
                    Vector2::zeros()
                };
            });
    }

    fn guard(&mut self) -> Result<(), Instability> {
        let p = &self.particles;
        let mut fluid_max: f64 = 0.0;
        let bad = |particle, field, value, why| Instability::Field {
            step: self.steps,
            time: self.time,
            particle,
            field,
            value,
            why,
        };
        for i in 0..p.len() {
            if !(p.v[i].x.is_finite() && p.v[i].y.is_finite()) {
                return Err(bad(i, "velocity", p.v[i].norm(), "not finite"));
            }
            if !(p.x[i].x.is_finite() && p.x[i].y.is_finite()) {
                return Err(bad(i, "position", p.x[i].norm(), "not finite"));
            }
            let dev = (p.rho[i] - self.params.rho0).abs() / self.params.rho0;
            if p.kind[i] == Kind::Fluid {
                fluid_max = fluid_max.max(dev);
            }
            if dev.is_nan() || dev > self.params.max_density_deviation {
                return Err(bad(
                    i,
                    "density",
                    p.rho[i],
                    "density deviation beyond solver.max_density_deviation",
                ));
            }
        }
        self.max_density_deviation_seen = self.max_density_deviation_seen.max(fluid_max);
        Ok(())
    }

    /// Largest |ρ − ρ0|/ρ0 over fluid particles at the end of any step so far (tracked by the
    /// run guard, which scans every particle anyway).
    pub fn max_density_deviation_seen(&self) -> f64 {
        self.max_density_deviation_seen
    }
}
