//! Regular particle arrays: the initial arrangements of scenes and the interior lattices on which
//! operator accuracy is measured (claims C3–C6, C8, C9).

use crate::kernel::Kernel;
use crate::neighbours::{CellList, Domain, NeighbourError, NeighbourList};
use crate::operators::SphContext;
use nalgebra::{Matrix2, Vector2};

/// Points `origin + (a·dx, b·dy)` for `a ∈ a_range`, `b ∈ b_range`, ordered row by row (b outer,
/// a inner).
pub fn rectangular(
    a_range: std::ops::RangeInclusive<i64>,
    b_range: std::ops::RangeInclusive<i64>,
    dx: f64,
    dy: f64,
    origin: Vector2<f64>,
) -> Vec<Vector2<f64>> {
    let mut out = Vec::new();
    for b in b_range {
        for a in a_range.clone() {
            out.push(origin + Vector2::new(a as f64 * dx, b as f64 * dy));
        }
    }
    out
}

/// A block of particles of uniform density with their neighbour lists: everything an
/// [`SphContext`] needs.
#[derive(Debug)]
pub struct ParticleBlock<K: Kernel> {
    /// Kernel.
    pub kernel: K,
    /// Smoothing length \[m\].
    pub h: f64,
    /// Topology.
    pub domain: Domain,
    /// Positions \[m\].
    pub x: Vec<Vector2<f64>>,
    /// Masses, `ρ dx dy`.
    pub mass: Vec<f64>,
    /// Densities.
    pub rho: Vec<f64>,
    /// Neighbour lists within `κ h`.
    pub neighbours: NeighbourList,
}

impl<K: Kernel> ParticleBlock<K> {
    /// Particles at `x`, each with volume `volume` \[m²\] and density `rho` \[kg/m³\]; neighbour
    /// lists from the cell list.
    pub fn new(
        kernel: K,
        h: f64,
        domain: Domain,
        x: Vec<Vector2<f64>>,
        volume: f64,
        rho: f64,
    ) -> Result<Self, NeighbourError> {
        let n = x.len();
        let mut neighbours = NeighbourList::new();
        CellList::new().search(&x, kernel.support() * h, &domain, &mut neighbours)?;
        Ok(ParticleBlock {
            kernel,
            h,
            domain,
            x,
            mass: vec![rho * volume; n],
            rho: vec![rho; n],
            neighbours,
        })
    }

    /// The operator context over this block.
    pub fn ctx(&self) -> SphContext<'_, K> {
        SphContext {
            kernel: self.kernel,
            h: self.h,
            domain: self.domain,
            x: &self.x,
            mass: &self.mass,
            rho: &self.rho,
            neighbours: &self.neighbours,
            pairs: None,
            terms: None,
        }
    }

    /// A field sampled at the particle positions.
    pub fn sample<T>(&self, f: impl Fn(Vector2<f64>) -> T) -> Vec<T> {
        self.x.iter().map(|&p| f(p)).collect()
    }
}

/// A particle `centre` inside a regular `dx × dy` lattice that covers its whole kernel support
/// with two spare rows: the interior set-up of the operator claims. Returns the block and the
/// index of the centre particle.
pub fn interior_probe<K: Kernel>(
    kernel: K,
    dx: f64,
    dy: f64,
    h: f64,
    centre: Vector2<f64>,
) -> (ParticleBlock<K>, usize) {
    let reach = kernel.support() * h;
    let na = (reach / dx).ceil() as i64 + 2;
    let nb = (reach / dy).ceil() as i64 + 2;
    let x = rectangular(-na..=na, -nb..=nb, dx, dy, centre);
    let centre_index = (nb * (2 * na + 1) + na) as usize;
    let block = ParticleBlock::new(kernel, h, Domain::open(), x, dx * dy, 1.0)
        .expect("a finite regular lattice is always searchable");
    (block, centre_index)
}

/// A test field: its name, the field and its exact Hessian.
pub type TestField = (&'static str, fn(Vector2<f64>) -> f64, Matrix2<f64>);

/// The test fields of the second-derivative claims (3.36): x², xy and y² with their exact
/// Hessians.
pub fn quadratics() -> [TestField; 3] {
    [
        ("x²", |x| x.x * x.x, Matrix2::new(2.0, 0.0, 0.0, 0.0)),
        ("xy", |x| x.x * x.y, Matrix2::new(0.0, 1.0, 1.0, 0.0)),
        ("y²", |x| x.y * x.y, Matrix2::new(0.0, 0.0, 0.0, 2.0)),
    ]
}

/// The lattice error of the second derivative (3.36) with coefficient `coeff` (the right 2D
/// value is 4) at `centre` of an [`interior_probe`] lattice: the worst over [`quadratics`] of
/// `max_ab |H_ab − H*_ab| / max_ab |H*_ab|` (H* the exact Hessian), and the computed Hessian of
/// x². Claims C6d–C6e and fig. 3-36.
pub fn hessian_error<K: Kernel>(
    kernel: K,
    dx: f64,
    dy: f64,
    h: f64,
    centre: Vector2<f64>,
    coeff: f64,
) -> (f64, Matrix2<f64>) {
    let (block, i) = interior_probe(kernel, dx, dy, h, centre);
    let ctx = block.ctx();
    let mut worst: f64 = 0.0;
    let mut hxx = Matrix2::zeros();
    for (k, (_, f, exact)) in quadratics().into_iter().enumerate() {
        let h = crate::operators::second_derivative_with_coefficient_at(
            &ctx,
            i,
            &block.sample(f),
            coeff,
        );
        worst = worst.max((h - exact).abs().max() / exact.abs().max());
        if k == 0 {
            hxx = h;
        }
    }
    (worst, hxx)
}

/// A small deterministic pseudo-random stream (SplitMix64): the same numbers on every machine
/// and run, for jittered lattices in tests and benchmarks. Not for statistics.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A stream from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// Next value, uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Displaces every point by a uniform random offset in `±amplitude · (dx, dy)` (e.g. 0.1 for a
/// ±10 % jitter), reproducibly from `seed`.
pub fn jitter(x: &mut [Vector2<f64>], dx: f64, dy: f64, amplitude: f64, seed: u64) {
    let mut rng = SplitMix64::new(seed);
    for p in x {
        p.x += (2.0 * rng.next_f64() - 1.0) * amplitude * dx;
        p.y += (2.0 * rng.next_f64() - 1.0) * amplitude * dy;
    }
}
