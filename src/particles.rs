//! Particle storage: structure of arrays, one entry per particle in every array.

use crate::kernel::Kernel;
use crate::neighbours::{Domain, NeighbourList};
use crate::operators::SphContext;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// What a particle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum Kind {
    /// Moves with the flow.
    Fluid = 0,
    /// First boundary row: fixed, v = 0.
    Wall = 1,
    /// Further boundary rows (total thickness ≥ the kernel support): fixed, v = 0.
    Dummy = 2,
    /// Inflow buffer upstream of a die inlet: moves with a prescribed velocity, becomes `Fluid`
    /// when it crosses the inlet.
    Inflow = 3,
}

impl Kind {
    /// Fluid or inflow-buffer particle: one that moves with the flow (the others are fixed).
    #[inline(always)]
    pub fn is_moving(self) -> bool {
        matches!(self, Kind::Fluid | Kind::Inflow)
    }

    /// Wall or dummy particle: a fixed boundary particle (the complement of [`Kind::is_moving`]).
    #[inline(always)]
    pub fn is_boundary(self) -> bool {
        matches!(self, Kind::Wall | Kind::Dummy)
    }
}

/// Particle fields (SI units; 2D masses per metre of depth).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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

/// Reorders `v` so that its new entry `k` is its old entry `order[k]`; an empty `v` (a workspace
/// array the scene does not use) stays empty.
///
/// # Panics
/// If `v` is not empty and `order` is not a permutation of `0..v.len()`.
pub fn permute_vec<T: Clone>(v: &mut Vec<T>, order: &[u32]) {
    if v.is_empty() {
        return;
    }
    assert_eq!(v.len(), order.len(), "one index per entry");
    let mut seen = vec![false; order.len()];
    let new: Vec<T> = order
        .iter()
        .map(|&i| {
            let i = i as usize;
            assert!(!std::mem::replace(&mut seen[i], true), "index {i} twice");
            v[i].clone()
        })
        .collect();
    *v = new;
}

/// Applies `$f` to every per-particle array of `$p` (the one list of the fields, in the order
/// `retain` and `permute` have always visited them). `$f` is written once and expanded for
/// each field, so it may be generic over the element type.
macro_rules! for_each_field {
    ($p:expr, |$v:ident| $f:expr) => {
        for_each_field!(@each $p, $v, $f, x, v, rho, mass, p, kind, mirror)
    };
    (@each $p:expr, $v:ident, $f:expr, $($field:ident),*) => {
        $({
            let $v = &mut $p.$field;
            $f;
        })*
    };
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

    /// Operator context over these particles (`pairs`: the kernel terms of `neighbours` at the
    /// current positions, or `None` to evaluate them where needed).
    pub fn ctx<'a, K: Kernel>(
        &'a self,
        kernel: K,
        h: f64,
        domain: Domain,
        neighbours: &'a NeighbourList,
        pairs: Option<&'a crate::operators::PairTable>,
    ) -> SphContext<'a, K> {
        SphContext {
            kernel,
            h,
            domain,
            x: &self.x,
            mass: &self.mass,
            rho: &self.rho,
            neighbours,
            pairs,
            terms: None,
        }
    }

    /// Counts of (fluid, wall, dummy) particles; inflow-buffer particles count as fluid.
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for k in &self.kind {
            match k {
                Kind::Fluid | Kind::Inflow => c.0 += 1,
                Kind::Wall => c.1 += 1,
                Kind::Dummy => c.2 += 1,
            }
        }
        c
    }

    /// Number of particles of one kind.
    pub fn count(&self, kind: Kind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }

    /// Keeps the particles for which `keep(i)` holds, in order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn filter<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().expect("one flag per particle"));
        }
        for_each_field!(self, |v| filter(v, keep));
    }

    /// Renumbers the particles: new particle `k` is old particle `order[k]` (`order` a
    /// permutation of `0..len()`).
    pub fn permute(&mut self, order: &[u32]) {
        for_each_field!(self, |v| permute_vec(v, order));
    }

    /// Appends a copy of particle `i` moved to `x` (its velocity, density, mass and kind kept).
    pub fn push_copy(&mut self, i: usize, x: Vector2<f64>) {
        self.x.push(x);
        self.mirror.push(x);
        self.v.push(self.v[i]);
        self.rho.push(self.rho[i]);
        self.mass.push(self.mass[i]);
        self.p.push(self.p[i]);
        self.kind.push(self.kind[i]);
    }

    /// A slit die, fluid at rest: `nx × ny` fluid particles at `((a + ½)dx, (b + ½)dy)` filling
    /// `[0, nx dx] × [0, width]` (the exit at x = nx dx); an inflow buffer of `inflow` columns at
    /// `x = −(k + ½)dx`; and `layers` boundary rows below y = 0 and above y = width (spacing dy,
    /// first row `Wall`, the rest `Dummy`) over the die and the buffer, each boundary particle with
    /// its mirror point across its wall line. Every particle has mass `rho dx dy`.
    pub fn die(
        nx: usize,
        ny: usize,
        inflow: usize,
        dx: f64,
        dy: f64,
        layers: usize,
        rho: f64,
    ) -> Particles {
        let width = ny as f64 * dy;
        let mass = rho * dx * dy;
        let mut p = Particles::default();
        p.push_block(0..nx as i64, ny, dx, dy, mass, rho, Kind::Fluid);
        p.push_block(-(inflow as i64)..0, ny, dx, dy, mass, rho, Kind::Inflow);
        p.push_wall_rows(
            -(inflow as i64)..nx as i64,
            dx,
            dy,
            width,
            layers,
            mass,
            rho,
        );
        p
    }

    /// Particles of `kind` at rest at `((a + ½)dx, (b + ½)dy)`, rows `b = 0..ny` outer, columns
    /// `a` inner in ascending order.
    #[allow(clippy::too_many_arguments)]
    fn push_block(
        &mut self,
        columns: std::ops::Range<i64>,
        ny: usize,
        dx: f64,
        dy: f64,
        mass: f64,
        rho: f64,
        kind: Kind,
    ) {
        for b in 0..ny {
            for a in columns.clone() {
                let x = Vector2::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dy);
                self.push(x, mass, rho, kind);
            }
        }
    }

    /// `layers` boundary rows below y = 0 and above y = `width` at `y = −(k + ½)dy` and
    /// `width + (k + ½)dy`, one particle per column `a` at `x = (a + ½)dx` (the first row `Wall`,
    /// the rest `Dummy`), each with its mirror point across its wall line.
    #[allow(clippy::too_many_arguments)]
    fn push_wall_rows(
        &mut self,
        columns: std::ops::Range<i64>,
        dx: f64,
        dy: f64,
        width: f64,
        layers: usize,
        mass: f64,
        rho: f64,
    ) {
        for k in 0..layers {
            let kind = if k == 0 { Kind::Wall } else { Kind::Dummy };
            let off = (k as f64 + 0.5) * dy;
            for a in columns.clone() {
                let xa = (a as f64 + 0.5) * dx;
                self.push_with_mirror(
                    Vector2::new(xa, -off),
                    Vector2::new(xa, off),
                    mass,
                    rho,
                    kind,
                );
                self.push_with_mirror(
                    Vector2::new(xa, width + off),
                    Vector2::new(xa, width - off),
                    mass,
                    rho,
                    kind,
                );
            }
        }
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
        p.push_block(0..nx as i64, ny, dx, dy, mass, rho, Kind::Fluid);
        p.push_wall_rows(0..nx as i64, dx, dy, width, layers, mass, rho);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_vec_renumbers_and_leaves_an_empty_array_alone() {
        let mut v = vec![10, 11, 12, 13];
        permute_vec(&mut v, &[2, 0, 3, 1]);
        assert_eq!(v, [12, 10, 13, 11]);
        let mut empty: Vec<f64> = Vec::new();
        permute_vec(&mut empty, &[1, 0]);
        assert!(empty.is_empty());
    }

    #[test]
    #[should_panic(expected = "twice")]
    fn permute_vec_refuses_an_index_twice() {
        permute_vec(&mut vec![1, 2, 3], &[0, 1, 1]);
    }

    #[test]
    fn particles_permute_every_field_together() {
        let mut p = Particles::default();
        for k in 0..3 {
            let x = Vector2::new(k as f64, 0.0);
            p.push_with_mirror(
                x,
                x + Vector2::new(0.0, 1.0),
                1.0 + k as f64,
                1000.0,
                Kind::Fluid,
            );
            p.v[k] = Vector2::new(0.0, k as f64);
            p.p[k] = 5.0 * k as f64;
        }
        p.kind[0] = Kind::Wall;
        p.permute(&[2, 0, 1]);
        assert_eq!(p.x[0].x, 2.0);
        assert_eq!(p.v[0].y, 2.0);
        assert_eq!(p.mass, [3.0, 1.0, 2.0]);
        assert_eq!(p.p, [10.0, 0.0, 5.0]);
        assert_eq!(p.kind[1], Kind::Wall);
        assert!((0..3).all(|k| p.mirror[k] == p.x[k] + Vector2::new(0.0, 1.0)));
    }
}
