//! Free-surface detection inside a step ([`crate::free_surface`]).

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::particles::Kind;

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// Flags the fluid particles with `n_i < β n_ref` ([`crate::free_surface::detect`]), `n_i`
    /// the number density of the previous corrector (at `x^{n−½}`; before the first step, of the
    /// initial positions).
    pub(super) fn detect_free_surface(&mut self, beta: f64) {
        if !self.number_density_valid {
            let ctx = self.ctx();
            let mut n = vec![0.0; self.particles.len()];
            crate::operators::number_density(&ctx, &mut n);
            self.number_density = n;
            self.number_density_valid = true;
        }
        for (c, &k) in self.fluid_flag.iter_mut().zip(&self.particles.kind) {
            *c = k == Kind::Fluid;
        }
        crate::free_surface::detect(
            &self.number_density,
            &self.fluid_flag,
            beta,
            &mut self.surface,
        );
    }
}
