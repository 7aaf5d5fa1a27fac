//! The particle storage re-sorted by cell (`solver.reorder_interval`), so that the neighbours of
//! a particle sit near it in memory.

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::neighbours::NeighbourError;

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// Renumbers the particles in the order of the cell list of their current positions: new
    /// particle `k` is old particle `order[k]`, `order` the particles sorted by cell
    /// (`c = c_y n_x + c_x`, cells of side the support radius `κh`), ascending old index within a
    /// cell ([`crate::neighbours::CellList::order`]). Every per-particle array that carries over
    /// between steps (the particles' and the solver's workspace, `for_each_workspace`) is
    /// permuted with them, so the state is the same set of particles with the same values;
    /// scratch that each step recomputes before reading it is left alone.
    ///
    /// Why: a die's inflow appends its new particles and its outflow removes the old ones, so the
    /// storage order drifts from the spatial order, and each pair sum then gathers its
    /// neighbours' values from scattered memory. What changes: the order of each neighbour list
    /// (the lists are built by cell, ascending index within a cell), hence the order of the
    /// floating-point sums, at the rounding level; and the order of the rows of `particles.csv`.
    /// Deterministic (a counting sort, serial), so the same whatever the thread count.
    pub fn reorder_by_cell(&mut self) -> Result<(), NeighbourError> {
        let radius = self.kernel.support() * self.params.h;
        self.cells.build(&self.particles.x, radius, &self.domain)?;
        let order = self.cells.order();
        self.particles.permute(order);
        macro_rules! permute {
            ($($f:ident),*) => {
                $( crate::particles::permute_vec(&mut self.$f, order); )*
            };
        }
        for_each_workspace!(permute);
        Ok(())
    }
}
