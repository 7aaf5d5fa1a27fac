//! Particle shifting: a small displacement of each fluid particle down the gradient of the
//! particle concentration after each step, which keeps the particle distribution regular where
//! the pressure alone does not (fluid in tension, near walls at p ≈ 0).

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::particles::Kind;
use nalgebra::Vector2;
use rayon::prelude::*;

/// The tensile-correction weight `R` and power `n` of the shifting gradient (Monaghan 2000, as in
/// Lind et al. 2012 eq. 14 and Sun et al. 2017).
const TENSILE_R: f64 = 0.2;
const TENSILE_N: i32 = 4;
/// Largest shift of one step, in particle spacings (a guard; the shifts of a regular flow are
/// orders of magnitude smaller).
const MAX_SHIFT: f64 = 0.1;

/// The parameters of particle shifting (`solver.shifting`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shifting {
    /// `A` of the shifting diffusivity `D = A h U Δt` \[–\] (δ+-SPH's `(2h)² CFL Ma` is `A = 4`).
    pub coefficient: f64,
    /// `U`, the scene's reference velocity \[m/s\].
    pub reference_velocity: f64,
    /// The particle spacing Δx of the tensile correction's `W(Δx)` \[m\].
    pub spacing: f64,
}

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// Shifts every fluid particle by
    ///
    /// $$ \delta\mathbf r_i = -A\,h\,U\,\Delta t \sum_j V_j
    ///    \left[1 + R\left(\frac{W_{ij}}{W(\Delta x)}\right)^n\right] \nabla_i W_{ij} $$
    ///
    /// over all neighbours (fluid, inflow, wall and dummy: a wall's particles count as fluid does,
    /// so a particle that has drifted into a wall is moved back out), `R = 0.2`, `n = 4`
    /// (Lind et al. 2012, eqs. 13–14, with the diffusivity of δ+-SPH, Sun et al. 2017, eq. 20:
    /// `U` the reference velocity, not the particle's, so that slow fluid at walls is shifted too).
    /// Free-surface correction: a particle that is on the free surface or has a free-surface
    /// neighbour keeps only the part of `δr` tangential to the surface, whose normal is
    /// `n_i = −∇C_i/|∇C_i|`, `∇C_i = Σ_j V_j ∇_i W_ij` (Lind et al. 2012 §3.2), so that the
    /// surface is not moved through the fluid. Each shift is capped at 0.1 Δx. The velocity and
    /// density are not corrected for the shift (δ+-SPH's first-order neglect: the shifts are small
    /// against the step's displacement). The kernel terms are the step's, at x^{n+½}.
    pub(super) fn shift_particles(&mut self, dt: f64, shifting: &Shifting) {
        let h = self.params.h;
        let w_dx = self.kernel.w(shifting.spacing, h);
        let diffusivity = shifting.coefficient * h * shifting.reference_velocity * dt;
        let cap = MAX_SHIFT * shifting.spacing;
        let n = self.particles.len();
        self.shift.resize(n, Vector2::zeros());
        let ctx = pass_ctx_terms!(self);
        let (kind, surface) = (&self.particles.kind, &self.surface);
        self.shift.par_iter_mut().enumerate().for_each(|(i, dr)| {
            *dr = Vector2::zeros();
            if kind[i] != Kind::Fluid {
                return;
            }
            let (mut grad_c, mut grad_tensile, mut near_surface) =
                (Vector2::zeros(), Vector2::zeros(), surface[i]);
            ctx.for_pairs_fw(i, |j, x_ij, f_ij, w_ij| {
                let grad_w_ij = x_ij * (f_ij * ctx.volume(j));
                grad_c += grad_w_ij;
                grad_tensile += grad_w_ij * (1.0 + TENSILE_R * (w_ij / w_dx).powi(TENSILE_N));
                near_surface |= surface[j];
            });
            let mut s = -grad_tensile * diffusivity;
            if near_surface {
                if let Some(normal) = grad_c.try_normalize(0.0) {
                    s -= normal * normal.dot(&s);
                }
            }
            let length = s.norm();
            *dr = if length > cap { s * (cap / length) } else { s };
        });
        let (domain, shift) = (self.domain, &self.shift);
        self.particles
            .x
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, x)| {
                *x += shift[i];
                domain.wrap(x);
            });
    }
}
