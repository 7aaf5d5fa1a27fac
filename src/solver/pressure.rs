//! The WSPH pressure: the equation of state, the free-surface condition and the walls' pressure.

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::methods::{SurfacePressure, WallPressure};
use rayon::prelude::*;

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// `p = p0 + c²(ρ − ρ0)` (3.38) at every particle; with the mirror
    /// (`surface_pressure = mirror`) free-surface particles carry p = 0 (the Dirichlet condition
    /// of (4.1)); with `wall_pressure = fluid` the walls' pressure then comes from the fluid
    /// ([`Sph::wall_pressure_from_fluid`]).
    pub(super) fn equation_of_state(&mut self) {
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
        for (p, &s) in self.particles.p.iter_mut().zip(&self.surface) {
            if s && self.params.surface_pressure == SurfacePressure::Mirror {
                *p = 0.0;
            }
        }
        if self.params.wall_pressure == WallPressure::Fluid {
            self.wall_pressure_from_fluid();
        }
    }
}
