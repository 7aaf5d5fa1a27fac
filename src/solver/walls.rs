//! Wall and dummy particles: their pressure from the fluid (zero normal gradient) and the
//! velocities the viscous and velocity-gradient sums see there (zero, mirrored, or the no-slip
//! extrapolation).

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::methods::WallVelocity;
use crate::operators::{for_each_particle, PointNeighbourhood};
use nalgebra::Vector2;

thread_local! {
    /// Per-thread candidate buffer for the boundary-velocity fits (no allocation per particle).
    static SCRATCH: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// `p_b = max(p0, Σ_f p_f W_bf / Σ_f W_bf)` over the moving neighbours of each wall or dummy
    /// particle (`p0` where there are none) and `ρ_b = ρ0 + (p_b − p0)/c²`. The floor at `p0`
    /// keeps a wall from pulling fluid in: without it, fluid under tension near the die inlet
    /// (acoustic noise of ±50 kPa about p ≈ 0) was drawn into the dummy layers within 20 ms.
    pub(super) fn wall_pressure_from_fluid(&mut self) {
        let ctx = pass_ctx!(self);
        let kind = &self.particles.kind;
        let p = &self.particles.p;
        let p0 = self.params.p0;
        let moving = |j: usize| kind[j].is_moving();
        let mut p_wall = std::mem::take(&mut self.wall_scratch);
        p_wall.resize(kind.len(), 0.0);
        for_each_particle(&mut p_wall, |i| {
            if kind[i].is_boundary() {
                crate::operators::shepard_at(&ctx, i, moving, p)
                    .unwrap_or(p0)
                    .max(p0)
            } else {
                p[i]
            }
        });
        let (c2, rho0) = (self.params.c * self.params.c, self.params.rho0);
        for (i, &p_b) in p_wall.iter().enumerate() {
            if self.particles.kind[i].is_boundary() {
                self.particles.p[i] = p_b;
                self.particles.rho[i] = rho0 + (p_b - p0) / c2;
            }
        }
        self.wall_scratch = p_wall;
    }

    pub(super) fn boundary_velocities(&mut self) {
        let (kind, v, x, mirror) = (
            &self.particles.kind,
            &self.particles.v,
            &self.particles.x,
            &self.particles.mirror,
        );
        let mode = self.params.wall_velocity;
        // The fits use the moving particles only: querying their own cells returns the kept
        // subsequence of the full query, in the same order, so the fits are the same.
        let moving = |j: usize| kind[j].is_moving();
        if mode != WallVelocity::Zero {
            self.moving_cells.build_subset_of(&self.cells, moving);
        }
        let (kernel, h, domain, cells) =
            (self.kernel, self.params.h, self.domain, &self.moving_cells);
        for_each_particle(&mut self.v_eff, |i| {
            if kind[i].is_moving() || mode == WallVelocity::Zero {
                return v[i];
            }
            let q = mirror[i];
            SCRATCH.with(|buf| {
                let mut candidates = buf.borrow_mut();
                cells.neighbours_of_point_into(&domain, q, &mut candidates);
                let near = PointNeighbourhood {
                    kernel,
                    h,
                    domain,
                    x,
                    q,
                    candidates: &candidates,
                };
                let ghost = if mode == WallVelocity::Mirror {
                    // v_b = −v(q_b), v interpolated (linear MLS) from the fluid at the reflection
                    // q_b of the boundary particle across its wall.
                    near.interpolate_linear(moving, v).map(|vq| -vq)
                } else {
                    // The no-slip quadratic fit around q_b, evaluated at the boundary particle.
                    let half = (q - x[i]) * 0.5;
                    let d = half.norm();
                    near.extrapolate_no_slip(x[i] + half, half / d, moving, v, -d)
                };
                ghost.unwrap_or_else(Vector2::zeros)
            })
        });
    }
}
