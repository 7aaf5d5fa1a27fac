//! The momentum equation: the accelerations of the fluid from the stress divergence, the viscous
//! term and (WSPH) the pressure gradient, and the velocity update.

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::methods::{PressureGradient, SurfacePressure};
use crate::operators::{
    div_over_rho_at, for_each_particle, grad_over_rho_symmetric_at, gradient_at,
    mirror_pressure_gradient_at, momentum_sums_at, SphContext,
};
use crate::particles::Kind;
use nalgebra::Vector2;
use rayon::prelude::*;

/// The pressure-gradient operator of the momentum equation, the same for WSPH and for the ISPH
/// velocity correction.
#[derive(Clone, Copy, Debug)]
pub(super) struct PressureGradientRule {
    /// The product form instead of the difference form (3.16).
    pub(super) symmetric: bool,
    /// Free-surface particles use the zero-pressure mirror (4.1).
    pub(super) mirror: bool,
}

impl PressureGradientRule {
    /// `(∇p)_i`: at a free-surface particle with the mirror `2 Σ V_j p_j ∇W` (4.1); otherwise
    /// `Σ V_j (p_j − p_i)∇W` (3.16) or `ρ_i Σ m_j (p_i/ρ_i² + p_j/ρ_j²)∇W`.
    #[inline(always)]
    pub(super) fn at<K: Kernel>(
        &self,
        ctx: &SphContext<K>,
        i: usize,
        p: &[f64],
        surface: &[bool],
    ) -> Vector2<f64> {
        if self.mirror && surface[i] {
            mirror_pressure_gradient_at(ctx, i, p)
        } else if self.symmetric {
            grad_over_rho_symmetric_at(ctx, i, p) * ctx.rho[i]
        } else {
            gradient_at(ctx, i, p)
        }
    }
}

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    pub(super) fn pressure_gradient(&self) -> PressureGradientRule {
        // ISPH: the difference form (3.16), the thesis's Case 3 gradient. The product form adds
        // `p_i Σ V_j ∇W`, which does not vanish where the support is truncated; with the
        // projection's pressures it blew a die apart at the exit within 13 steps (measured).
        // With the full-stress viscous term that truncated part would balance the viscous
        // sums' at the free surface, as in WSPH: measured on the benchmark die, it swells more
        // at ny = 10 (1.099 against 1.071) but is unstable at ny = 20 (13 ms; STUDIES.md).
        PressureGradientRule {
            symmetric: self.params.pressure_gradient == PressureGradient::Symmetric
                && self.projection.is_none(),
            mirror: self.params.surface_pressure == SurfacePressure::Mirror
                || self.projection.is_some(),
        }
    }

    /// Accelerations of the fluid from the stress divergence, with or without the pressure
    /// gradient ([`Self::pressure_gradient_at`]).
    pub(super) fn momentum(&mut self, with_pressure: bool) {
        let pp = &self.particles;
        self.terms.compute(&pp.mass, &pp.rho, &pp.p);
        let ctx = pass_ctx!(self).with_terms(&self.terms);
        let (kind, p, rho, v_eff, stress, div_t, surface) = (
            &self.particles.kind,
            &self.particles.p,
            &self.particles.rho,
            &self.v_eff,
            &self.stress,
            &self.div_t,
            &self.surface,
        );
        let mu = self.model.viscosity();
        let case = self.params.case;
        let with_stress = self.needs_stress_pass();
        let gradient = self.pressure_gradient();
        let transpose = self.full_stress().then_some(self.viscous_lt.as_slice());
        let moving = |j: usize| kind[j].is_moving();
        for_each_particle(&mut self.acc, |i| {
            if kind[i] != Kind::Fluid {
                return Vector2::zeros();
            }
            if case == 3 {
                // `div − ∇p/ρ + (μ/ρ)∇²v` (+ the full-stress term) with the sums in one loop
                // (the same numbers as `div_over_rho_at`, `self.pressure_gradient().at` and
                // `laplacian_at`).
                let sums = momentum_sums_at(
                    &ctx,
                    i,
                    with_stress.then_some(stress.as_slice()),
                    p,
                    gradient.symmetric,
                    v_eff,
                    transpose,
                    moving,
                );
                let (div, g, lap) = (sums.div, sums.grad, sums.lap);
                let grad_p = if !with_pressure {
                    Vector2::zeros()
                } else if gradient.mirror && surface[i] {
                    mirror_pressure_gradient_at(&ctx, i, p)
                } else if gradient.symmetric {
                    g * ctx.rho[i]
                } else {
                    g
                };
                let a = div - grad_p / rho[i] + lap * (mu / rho[i]);
                return if transpose.is_some() {
                    a + sums.div_lt
                } else {
                    a
                };
            }
            let div = if with_stress {
                div_over_rho_at(&ctx, i, stress)
            } else {
                Vector2::zeros()
            };
            let grad_p = |i| {
                if with_pressure {
                    gradient.at(&ctx, i, p, surface)
                } else {
                    Vector2::zeros()
                }
            };
            match case {
                1 => div,
                2 => div - grad_p(i) / rho[i],
                // Case 4 (Case 3 returned above).
                _ => (div_t[i] - grad_p(i)) / rho[i],
            }
        });
    }

    /// `v^{n+1} = vⁿ + Δt (a + F)` on fluid particles (`F` the body force, where x is below
    /// `body_force_x_max`); with `semi_implicit` the velocities before it are kept for the
    /// Helmholtz solve.
    pub(super) fn kick(&mut self, dt: f64, semi_implicit: bool) {
        let body = self.params.body_force;
        let x_max = self.params.body_force_x_max;
        if semi_implicit {
            self.v_before.clone_from(&self.particles.v);
        }
        let (kind, x) = (&self.particles.kind, &self.particles.x);
        let acc = &self.acc;
        self.particles
            .v
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, v)| {
                if kind[i] == Kind::Fluid {
                    *v += acc[i] * dt;
                    if x[i].x < x_max {
                        *v += body * dt;
                    }
                }
            });
    }
}
