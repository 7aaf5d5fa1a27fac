//! The open boundaries of a die: the inflow buffer fed from the fluid downstream, and the
//! outflow limit past which particles leave (physics.md §5.3 leaves the inflow open; this is the
//! choice made here).

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::methods::InflowProfile;
use crate::operators::PointNeighbourhood;
use crate::particles::Kind;
use nalgebra::Vector2;

/// Inflow buffer and outflow limit of a die (physics.md §5.3 leaves the inflow open; this is the
/// choice made here).
///
/// The buffer is a block of `Inflow` particles upstream of the inlet x = `inlet_x`, in rows at the
/// fluid's initial y positions. Every step each buffer particle takes a velocity `(v_x(y), 0)` and
/// a density from the fluid just downstream ([`InflowProfile`]) and moves along x with the
/// x-component of its XSPH velocity, as it will once it is fluid (so a row's spacing does not
/// change as it crosses the inlet; with XSPH a particle's motion differs from its velocity by up
/// to 13 % in the die's core at h = 0.32 H). When a buffer particle
/// crosses the inlet it becomes fluid and a copy of it (same y, velocity, density, mass and
/// stress history) is inserted `buffer_length` upstream, so the buffer stays full. Particles
/// beyond x = `outlet_x` are removed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenBoundary {
    /// Inlet position \[m\].
    pub inlet_x: f64,
    /// Buffer length (columns × dx) \[m\].
    pub buffer_length: f64,
    /// Probe distance downstream of the inlet (the profile station) \[m\].
    pub probe_distance: f64,
    /// Outflow limit \[m\].
    pub outlet_x: f64,
    /// Die width (walls at y = 0 and y = width) \[m\].
    pub width: f64,
    /// The slab `[x0, x1)` of the die over which the developed profile's mean velocity and the
    /// buffer density are measured \[m\].
    pub slab: (f64, f64),
    /// How the buffer velocity is set.
    pub profile: InflowProfile,
    /// The developed profile's mean velocity ū \[m/s\], when the scene sets it (the benchmark
    /// die: `forcing.mean_velocity`); `None`: measured over `slab`.
    pub mean_velocity: Option<f64>,
}

/// Particles moved across the open boundaries by one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OpenBoundaryInfo {
    /// Buffer particles that became fluid (and as many inserted upstream).
    pub converted: usize,
    /// Particles removed past the outflow limit.
    pub removed: usize,
}

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// Sets the buffer particles' velocities and densities from the fluid just downstream (see
    /// [`OpenBoundary`] and [`InflowProfile`]).
    pub(super) fn inflow_buffer(&mut self, open: &OpenBoundary) {
        let (kernel, h, domain) = (self.kernel, self.params.h, self.domain);
        let p = &mut self.particles;
        if let InflowProfile::Developed = open.profile {
            let (x0, x1) = open.slab;
            let (mut flux, mut mass, mut rho_sum, mut n) = (0.0, 0.0, 0.0, 0usize);
            for i in 0..p.len() {
                if p.kind[i] == Kind::Fluid && p.x[i].x >= x0 && p.x[i].x < x1 {
                    flux += p.mass[i] * p.v[i].x;
                    mass += p.mass[i];
                    rho_sum += p.rho[i];
                    n += 1;
                }
            }
            if n == 0 {
                return;
            }
            let (u_mean, rho) = (
                open.mean_velocity.unwrap_or(flux / mass),
                rho_sum / n as f64,
            );
            let w = open.width;
            for i in 0..p.len() {
                if p.kind[i] == Kind::Inflow {
                    let y = p.x[i].y;
                    p.v[i] = Vector2::new(6.0 * u_mean * y * (w - y) / (w * w), 0.0);
                    p.rho[i] = rho;
                }
            }
            return;
        }
        let cells = &self.cells;
        let mut candidates = std::mem::take(&mut self.open_candidates);
        for i in 0..p.len() {
            if p.kind[i] != Kind::Inflow {
                continue;
            }
            let q = Vector2::new(open.inlet_x + open.probe_distance, p.x[i].y);
            cells.neighbours_of_point_into(&domain, q, &mut candidates);
            let near = PointNeighbourhood {
                kernel,
                h,
                domain,
                x: &p.x,
                q,
                candidates: &candidates,
            };
            let keep = |j: usize| p.kind[j] == Kind::Fluid;
            let v = near.interpolate_linear(keep, &p.v);
            let rho = near.interpolate_linear(keep, &p.rho);
            if let (Some(v), Some(rho)) = (v, rho) {
                p.v[i] = Vector2::new(v.x, 0.0);
                p.rho[i] = rho;
            }
        }
        self.open_candidates = candidates;
    }

    /// Buffer particles past the inlet become fluid, each replaced by a copy `buffer_length`
    /// upstream; particles past the outflow limit are removed. Serial and in index order, so the
    /// particle order is the same whatever the thread count.
    pub(super) fn open_boundaries(&mut self, open: &OpenBoundary) {
        let n = self.particles.len();
        let mut info = OpenBoundaryInfo::default();
        let mut spawn = std::mem::take(&mut self.open_spawn);
        spawn.clear();
        for i in 0..n {
            if self.particles.kind[i] == Kind::Inflow && self.particles.x[i].x >= open.inlet_x {
                self.particles.kind[i] = Kind::Fluid;
                spawn.push(i);
                info.converted += 1;
            }
        }
        for &i in &spawn {
            let mut x = self.particles.x[i];
            x.x -= open.buffer_length;
            self.particles.push_copy(i, x);
            *self.particles.kind.last_mut().expect("just pushed") = Kind::Inflow;
            macro_rules! copy {
                ($($f:ident),*) => { $( let v = self.$f[i].clone(); self.$f.push(v); )* };
            }
            for_each_workspace!(copy);
        }
        self.open_spawn = spawn;
        let mut keep = std::mem::take(&mut self.open_keep);
        keep.clear();
        keep.extend((0..self.particles.len()).map(|i| {
            let k = self.particles.kind[i];
            !(k.is_moving() && self.particles.x[i].x > open.outlet_x)
        }));
        info.removed = keep.iter().filter(|&&k| !k).count();
        if info.removed > 0 {
            self.particles.retain(&keep);
            macro_rules! filter {
                ($($f:ident),*) => { $( { let mut k = keep.iter(); self.$f.retain(|_| *k.next().expect("flag")); } )* };
            }
            for_each_workspace!(filter);
        }
        self.open_keep = keep;
        self.open_info = info;
    }
}
