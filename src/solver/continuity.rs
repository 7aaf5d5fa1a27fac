//! The leapfrog's half drifts and its corrector: the continuity sum (the density rate), the XSPH
//! transport velocity and the number density, in one pass over the pairs.

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::methods::{DensityDiffusionForm, WallPressure};
use crate::operators::{for_each_particle, renormalised_gradient_over_at};
use crate::particles::Kind;
use nalgebra::Vector2;
use rayon::prelude::*;

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// Half drift: fluid positions with v̂, all densities with k.
    pub(super) fn drift(&mut self, half: f64) {
        let domain = self.domain;
        let p = &mut self.particles;
        let (kind, v_hat, drho) = (&p.kind, &self.v_hat, &self.drho);
        p.x.par_iter_mut().enumerate().for_each(|(i, x)| {
            if kind[i].is_moving() {
                *x += v_hat[i] * half;
                domain.wrap(x);
            }
        });
        p.rho
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, r)| *r += drho[i] * half);
    }

    /// The density rate of every particle whose density evolves, the XSPH velocity and the number
    /// density:
    ///
    /// $$ \dot\rho_i = \rho_i \sum_j V_j\, \mathbf v_{ij}\cdot\nabla_i W_{ij}
    ///    + \delta h c \sum_{j\,\mathrm{moving}} V_j\, \psi_{ij}\cdot\nabla_i W_{ij} $$
    ///
    /// (the continuity equation (3.12), with only the wall-normal part of `v_ij` between a
    /// boundary particle and a moving one; the second sum, over the fluid and inflow neighbours,
    /// is the density diffusion of δ-SPH for fluid particles when `solver.density_diffusion`
    /// δ > 0: `ψ_ij·∇W_ij = 2(ρ_j − ρ_i)|F_ij|`, `δ h c ∇²ρ` by the Laplacian (3.37), Molteni &
    /// Colagrossi 2009, or less `(⟨∇ρ⟩^L_i + ⟨∇ρ⟩^L_j)·∇W_ij`, Antuono et al. 2010,
    /// [`crate::methods::DensityDiffusionForm`]),
    /// `v̂_i = v_i − ε Σ_j v_ij W_ij / n_i` (XSPH) and `n_i = W(0) + Σ_j W_ij`.
    pub(super) fn continuity_and_xsph(&mut self) {
        let pp = &self.particles;
        self.terms.compute(&pp.mass, &pp.rho, &pp.p);
        self.wall_normal.clear();
        self.wall_normal.extend((0..pp.len()).map(|b| {
            if pp.kind[b].is_boundary() {
                (pp.mirror[b] - pp.x[b]).normalize()
            } else {
                Vector2::zeros()
            }
        }));
        let ctx = pass_ctx!(self).with_terms(&self.terms);
        let (kind, v, wall_normal) = (&self.particles.kind, &self.particles.v, &self.wall_normal);
        let eps_x = self.params.xsph_epsilon;
        let continuity_walls = self.params.wall_pressure == WallPressure::Continuity;
        let w0 = self.kernel.w(0.0, self.params.h);
        // δ-SPH (Molteni & Colagrossi 2009; Antuono et al. 2010): `δ h c` times the diffusion sum.
        let diffusion = self.params.density_diffusion * self.params.h * self.params.c;
        let antuono =
            diffusion > 0.0 && self.params.density_diffusion_form == DensityDiffusionForm::Antuono;
        let mut gradient = std::mem::take(&mut self.density_gradient);
        gradient.resize(kind.len(), Vector2::zeros());
        if antuono {
            let rho = &self.particles.rho;
            for_each_particle(&mut gradient, |i| {
                if kind[i].is_moving() {
                    renormalised_gradient_over_at(&ctx, i, |j| kind[j].is_moving(), rho)
                } else {
                    Vector2::zeros()
                }
            });
        }
        let g = &gradient;
        self.drho
            .par_iter_mut()
            .zip(self.v_hat.par_iter_mut())
            .zip(self.number_density.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((k, vh), nd))| {
                if kind[i].is_boundary() && !continuity_walls {
                    // Nothing of a boundary particle is evolved here: its pressure comes from
                    // the fluid, it does not move, and no pass reads its number density.
                    (*k, *vh, *nd) = (0.0, Vector2::zeros(), 0.0);
                    return;
                }
                let v_i = v[i];
                let (mut div, mut smooth, mut wsum) = (0.0, Vector2::zeros(), w0);
                let mut spread = 0.0;
                let diffuse = diffusion > 0.0 && kind[i] == Kind::Fluid;
                ctx.for_pairs_fw(i, |j, x_ij, f_ij, w| {
                    let v_ij = v_i - v[j];
                    let grad_w_ij = x_ij * f_ij;
                    let (b_i, b_j) = (kind[i].is_boundary(), kind[j].is_boundary());
                    let v_div = if b_i != b_j {
                        // Between a boundary particle and a moving one only the wall-normal part
                        // of the relative velocity counts: sliding along a wall at rest (and past
                        // its end, at a die exit) neither compresses nor expands either of them.
                        let n = wall_normal[if b_i { i } else { j }];
                        n * v_ij.dot(&n)
                    } else {
                        v_ij
                    };
                    div += ctx.volume(j) * v_div.dot(&grad_w_ij);
                    smooth += v_ij * w;
                    wsum += w;
                    if diffuse && kind[j].is_moving() {
                        spread += ctx.volume(j) * (ctx.rho[j] - ctx.rho[i]) * (-2.0 * f_ij);
                        if antuono {
                            spread -= ctx.volume(j) * (g[i] + g[j]).dot(&grad_w_ij);
                        }
                    }
                });
                *nd = wsum;
                (*k, *vh) = match kind[i] {
                    Kind::Fluid if diffuse => (
                        ctx.rho[i] * div + diffusion * spread,
                        v_i - smooth * (eps_x / wsum),
                    ),
                    Kind::Fluid => (ctx.rho[i] * div, v_i - smooth * (eps_x / wsum)),
                    // The buffer's density is set from the fluid downstream; it moves with the
                    // same XSPH velocity as fluid would, so that a row keeps its spacing as it
                    // crosses the inlet (with v instead, the rows were compressed by v/v̂ there:
                    // up to 20 % at h = 0.32 H, where XSPH slows the core markedly).
                    // Rows stay at their y.
                    Kind::Inflow => (0.0, Vector2::new(v_i.x - smooth.x * (eps_x / wsum), 0.0)),
                    Kind::Wall | Kind::Dummy => (ctx.rho[i] * div, Vector2::zeros()),
                };
            });
        self.density_gradient = gradient;
        self.number_density_valid = true;
    }
}
