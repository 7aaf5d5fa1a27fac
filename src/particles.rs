//! Particle storage: structure of arrays, one entry per particle in every array.

use crate::kernel::Kernel;
use crate::neighbours::{Domain, NeighbourList};
use crate::operators::SphContext;
use nalgebra::Vector2;

/// What a particle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Moves with the flow.
    Fluid = 0,
    /// First boundary row: fixed, v = 0.
    Wall = 1,
    /// Further boundary rows (total thickness ≥ the kernel support): fixed, v = 0.
    Dummy = 2,
}

/// Particle fields (SI units; 2D masses per metre of depth).
#[derive(Clone, Debug, Default)]
pub struct Particles {
    /// Positions \[m\].
    pub x: Vec<Vector2<f64>>,
    /// Velocities \[m/s\].
    pub v: Vec<Vector2<f64>>,
    /// Densities \[kg/m³\].
    pub rho: Vec<f64>,
    /// Masses \[kg/m\].
    pub mass: Vec<f64>,
    /// Pressures \[Pa\].
    pub p: Vec<f64>,
    /// Kinds.
    pub kind: Vec<Kind>,
    /// For a boundary particle, its reflection across the wall it belongs to (a point inside the
    /// fluid where the mirrored velocity is sampled); for a fluid particle, its own position.
    pub mirror: Vec<Vector2<f64>>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends one fluid particle at rest with density `rho`.
    pub fn push(&mut self, x: Vector2<f64>, mass: f64, rho: f64, kind: Kind) {
        self.push_with_mirror(x, x, mass, rho, kind);
    }

    /// Appends one particle at rest; `mirror` is its reflection across its wall (boundary) or
    /// its own position (fluid).
    pub fn push_with_mirror(
        &mut self,
        x: Vector2<f64>,
        mirror: Vector2<f64>,
        mass: f64,
        rho: f64,
        kind: Kind,
    ) {
        self.mirror.push(mirror);
        self.x.push(x);
        self.v.push(Vector2::zeros());
        self.rho.push(rho);
        self.mass.push(mass);
        self.p.push(0.0);
        self.kind.push(kind);
    }

    /// Operator context over these particles.
    pub fn ctx<'a, K: Kernel>(
        &'a self,
        kernel: K,
        h: f64,
        domain: Domain,
        neighbours: &'a NeighbourList,
    ) -> SphContext<'a, K> {
        SphContext {
            kernel,
            h,
            domain,
            x: &self.x,
            mass: &self.mass,
            rho: &self.rho,
            neighbours,
        }
    }

    /// Counts of (fluid, wall, dummy) particles.
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for k in &self.kind {
            match k {
                Kind::Fluid => c.0 += 1,
                Kind::Wall => c.1 += 1,
                Kind::Dummy => c.2 += 1,
            }
        }
        c
    }

    /// A plane channel, fluid at rest: `nx × ny` fluid particles at `((a + ½)dx, (b + ½)dy)` filling
    /// `[0, nx dx] × [0, width]`, and `layers` boundary rows below y = 0 and above y = width at
    /// `y = −(k + ½)dy` and `width + (k + ½)dy` (the first row of each is `Wall`, the rest `Dummy`),
    /// each with its mirror point across the wall line y = 0 or y = width.
    /// Every particle has mass `rho dx dy`.
    pub fn channel(nx: usize, ny: usize, dx: f64, dy: f64, layers: usize, rho: f64) -> Particles {
        let width = ny as f64 * dy;
        let mass = rho * dx * dy;
        let mut p = Particles::default();
        for b in 0..ny {
            for a in 0..nx {
                p.push(
                    Vector2::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dy),
                    mass,
                    rho,
                    Kind::Fluid,
                );
            }
        }
        for k in 0..layers {
            let kind = if k == 0 { Kind::Wall } else { Kind::Dummy };
            let off = (k as f64 + 0.5) * dy;
            for a in 0..nx {
                let xa = (a as f64 + 0.5) * dx;
                p.push_with_mirror(
                    Vector2::new(xa, -off),
                    Vector2::new(xa, off),
                    mass,
                    rho,
                    kind,
                );
                p.push_with_mirror(
                    Vector2::new(xa, width + off),
                    Vector2::new(xa, width - off),
                    mass,
                    rho,
                    kind,
                );
            }
        }
        p
    }
}
