//! Shared set-ups of the verification files: the thesis's particle arrays and quadrature rules.

use nalgebra::Vector2;

/// A named regular particle array `dx × dy` with the thesis rule `h = 1.6 · max(dx, dy)`.
#[derive(Clone, Copy, Debug)]
pub struct Array {
    pub name: &'static str,
    pub dx: f64,
    pub dy: f64,
}

impl Array {
    /// h = `factor` · max(dx, dy).
    pub fn h(&self, factor: f64) -> f64 {
        factor * self.dx.max(self.dy)
    }

    /// Where the probe particle sits: off the lattice origin so that `f_i − f_j` of a quadratic
    /// has linear parts (physics.md §2.5 uses the same offset).
    pub fn centre(&self) -> Vector2<f64> {
        Vector2::new(0.37 * self.dx, -0.21 * self.dy)
    }
}

/// Unit square lattice.
pub const SQUARE: Array = Array {
    name: "square dx = dy",
    dx: 1.0,
    dy: 1.0,
};
/// Die-swell array, 25 across a 0.01 m die, 200 along 0.2 m (thesis §4.4, physics.md §6.1).
pub const DIE: Array = Array {
    name: "die 200x25 (1e-3 x 4e-4 m)",
    dx: 1e-3,
    dy: 4e-4,
};
/// Second-order channel, 300 × 33 over 0.2 × 0.01 m (thesis §4.3.2).
pub const CHANNEL: Array = Array {
    name: "channel 300x33",
    dx: 0.2 / 300.0,
    dy: 0.01 / 33.0,
};
/// Newtonian Poiseuille, 30 × 70 over 5e-4 × 1e-3 m (thesis §4.3.1).
pub const POISEUILLE: Array = Array {
    name: "Poiseuille 30x70",
    dx: 5e-4 / 30.0,
    dy: 1e-3 / 70.0,
};

/// The square lattice and the three thesis arrays.
pub const ARRAYS: [Array; 4] = [SQUARE, DIE, CHANNEL, POISEUILLE];

/// Gauss–Legendre nodes and weights on [-1, 1], 8 points (exact for degree ≤ 15), computed by
/// Newton's method on the Legendre polynomial P_8 (weights 2 / ((1 − t²) P_8'(t)²)).
pub fn gauss_legendre_8() -> [(f64, f64); 8] {
    const N: usize = 8;
    let legendre = |t: f64| {
        // (P_N(t), P_N'(t)) by the three-term recurrence.
        let (mut p0, mut p1) = (1.0, t);
        for k in 2..=N {
            let p2 = ((2 * k - 1) as f64 * t * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        (p1, N as f64 * (t * p1 - p0) / (t * t - 1.0))
    };
    let mut out = [(0.0, 0.0); N];
    for (k, slot) in out.iter_mut().enumerate() {
        let mut t = -(std::f64::consts::PI * (k as f64 + 0.75) / (N as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(t);
            let step = p / dp;
            t -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        let (_, dp) = legendre(t);
        *slot = (t, 2.0 / ((1.0 - t * t) * dp * dp));
    }
    out
}

/// ∫_a^b g(s) ds by 8-point Gauss–Legendre on each unit sub-interval [k, k+1] ⊂ [a, b] (a, b
/// integers). Kernel shapes are polynomials on unit intervals, so with a polynomial weight of
/// degree ≤ 15 − 5 the rule is exact up to rounding.
pub fn integrate_piecewise(a: i32, b: i32, g: impl Fn(f64) -> f64) -> f64 {
    let gl = gauss_legendre_8();
    let mut total = 0.0;
    for k in a..b {
        let (lo, hi) = (k as f64, k as f64 + 1.0);
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        total += gl.iter().map(|&(t, w)| w * g(mid + half * t)).sum::<f64>() * half;
    }
    total
}

/// Relative error of a vector against an exact one (norm-wise).
pub fn rel_err_vec(num: Vector2<f64>, exact: Vector2<f64>) -> f64 {
    (num - exact).norm() / exact.norm()
}
