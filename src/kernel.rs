//! Smoothing kernels (thesis §3.1, eqs. 3.3–3.4).
//!
//! A kernel is written `W(r, h) = σ_d / h^d · q(s)` with `s = r/h`, a dimensionless shape `q` with
//! compact support `s < κ` and a normalisation `σ_d` that makes `∫ W dV = 1` in `d` dimensions.
//! The solver is 2D; [`Kernel::w`] and [`Kernel::dw_dr`] are the 2D kernel. The 1D and 3D
//! constants are exposed through [`Kernel::sigma`] so that the normalisation claims (C1) can be
//! checked in every dimension the thesis quotes.
//!
//! ```
//! use swellsph::kernel::{Kernel, QuinticSpline};
//! let k = QuinticSpline;
//! let h = 1e-3;
//! assert_eq!(k.support(), 3.0);
//! assert_eq!(k.w(3.0 * h, h), 0.0);          // compact support
//! assert!(k.dw_dr(0.5 * h, h) < 0.0);        // decreasing
//! // W(0) = 66 · 7/(478π h²)
//! assert!((k.w(0.0, h) * h * h - 66.0 * 7.0 / (478.0 * std::f64::consts::PI)).abs() < 1e-15);
//! ```
//!
//! Implementations are zero-sized unit structs: generic code (`K: Kernel`) is monomorphised and the
//! kernel evaluation inlines into the hot loops (static dispatch).

use nalgebra::Vector2;

/// Space dimension of a normalisation constant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// One dimension: `∫ W dx = 1`.
    One,
    /// Two dimensions: `∫ W dA = 1` (the solver's dimension).
    Two,
    /// Three dimensions: `∫ W dV = 1`.
    Three,
}

impl Dim {
    /// The dimension as a number, `d`.
    pub fn d(self) -> i32 {
        match self {
            Dim::One => 1,
            Dim::Two => 2,
            Dim::Three => 3,
        }
    }
}

/// A radially symmetric, compactly supported smoothing kernel.
///
/// Required: the shape `q(s)`, its derivative `dq/ds`, the support `κ` (in units of `h`) and the
/// constants `σ_d`. Provided: the 2D kernel `w`, `dw_dr`, its gradient and `F(r) = (1/r) dW/dr`.
pub trait Kernel: Copy + Default + Send + Sync + std::fmt::Debug + 'static {
    /// Short name used in scene files and reports (e.g. `"quintic"`).
    const NAME: &'static str;

    /// Support radius in units of `h`: `W(r, h) = 0` for `r ≥ κ h`.
    fn support(&self) -> f64;

    /// Dimensionless shape `q(s)`, `s = r/h ≥ 0`; zero for `s ≥ κ`.
    fn shape(&self, s: f64) -> f64;

    /// Derivative of the shape, `dq/ds`; zero for `s ≥ κ`.
    fn shape_ds(&self, s: f64) -> f64;

    /// Normalisation `σ_d` for `h = 1`: `W = σ_d q(r/h) / h^d`.
    fn sigma(&self, dim: Dim) -> f64;

    /// 2D kernel value `W(r, h) = σ_2 q(r/h) / h²` \[1/m²\].
    #[inline(always)]
    fn w(&self, r: f64, h: f64) -> f64 {
        self.sigma(Dim::Two) / (h * h) * self.shape(r / h)
    }

    /// 2D radial derivative `dW/dr = σ_2 q'(r/h) / h³` \[1/m³\]; `≤ 0` for all the kernels here.
    #[inline(always)]
    fn dw_dr(&self, r: f64, h: f64) -> f64 {
        self.sigma(Dim::Two) / (h * h * h) * self.shape_ds(r / h)
    }

    /// `F(r) = (1/r) dW/dr` \[1/m⁴\], the factor of the Laplacian (3.37) and the second
    /// derivative (3.36). Finite at `r → 0` (all shapes here have `q'(0) = 0`), where its limit
    /// `σ_2 q''(0)/h⁴` is not needed: operators never evaluate `r = 0` pairs.
    #[inline(always)]
    fn f(&self, r: f64, h: f64) -> f64 {
        self.dw_dr(r, h) / r
    }

    /// Gradient with respect to `x_i`: `∇_i W_ij = (dW/dr) x_ij / r`, with `x_ij = x_i − x_j`.
    /// Zero for `r = 0`.
    #[inline(always)]
    fn grad_w(&self, x_ij: Vector2<f64>, h: f64) -> Vector2<f64> {
        let r = x_ij.norm();
        if r > 0.0 {
            x_ij * (self.dw_dr(r, h) / r)
        } else {
            Vector2::zeros()
        }
    }
}

/// Quintic spline of Morris, Fox & Zhu (1997), the thesis default (eq. 3.4); support `3h`.
///
/// `q(s) = (3−s)⁵ − 6(2−s)⁵ + 15(1−s)⁵` on `[0,1)`, `(3−s)⁵ − 6(2−s)⁵` on `[1,2)`, `(3−s)⁵` on
/// `[2,3)`, 0 beyond. `σ_1 = 1/120`, `σ_2 = 7/(478π)`, `σ_3 = 1/(120π)`.
///
/// The 3D constant often copied, `3/(359π)`, is 0.28 % too large (physics.md §1.1); this one
/// is exact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct QuinticSpline;

impl Kernel for QuinticSpline {
    const NAME: &'static str = "quintic";

    #[inline(always)]
    fn support(&self) -> f64 {
        3.0
    }

    // Without branches: `(k − s)₊ = max(k − s, 0)` switches each piece off past its knot, and a
    // switched-off piece adds an exact zero, so every value is the same as the piecewise
    // definition's `(3−s)⁵ − 6(2−s)⁵ + 15(1−s)⁵` (0 ≤ s < 1), `(3−s)⁵ − 6(2−s)⁵` (1 ≤ s < 2),
    // `(3−s)⁵` (2 ≤ s < 3), 0 beyond, to the last bit (tested); a neighbour loop visits
    // distances in no particular order, so branches would mispredict.
    #[inline(always)]
    fn shape(&self, s: f64) -> f64 {
        let p5 = |k: f64| {
            let t = (k - s).max(0.0);
            let t2 = t * t;
            t2 * t2 * t
        };
        p5(3.0) - 6.0 * p5(2.0) + 15.0 * p5(1.0)
    }

    #[inline(always)]
    fn shape_ds(&self, s: f64) -> f64 {
        let p4 = |k: f64| {
            let t = (k - s).max(0.0);
            let t2 = t * t;
            t2 * t2
        };
        -5.0 * p4(3.0) + 30.0 * p4(2.0) - 75.0 * p4(1.0)
    }

    #[inline(always)]
    fn sigma(&self, dim: Dim) -> f64 {
        match dim {
            Dim::One => 1.0 / 120.0,
            Dim::Two => 7.0 / (478.0 * std::f64::consts::PI),
            Dim::Three => 1.0 / (120.0 * std::f64::consts::PI),
        }
    }
}

/// Cubic B-spline of Monaghan & Lattanzio (1985), thesis eq. (3.3); support `2h`.
///
/// `q(s) = 2/3 − s² + s³/2` on `[0,1)`, `(2−s)³/6` on `[1,2)`, 0 beyond.
/// `σ_1 = 1`, `σ_2 = 15/(7π)`, `σ_3 = 3/(2π)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic";

    #[inline(always)]
    fn support(&self) -> f64 {
        2.0
    }

    #[inline(always)]
    fn shape(&self, s: f64) -> f64 {
        if s < 1.0 {
            2.0 / 3.0 - s * s + 0.5 * s * s * s
        } else if s < 2.0 {
            let t = 2.0 - s;
            t * t * t / 6.0
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn shape_ds(&self, s: f64) -> f64 {
        if s < 1.0 {
            -2.0 * s + 1.5 * s * s
        } else if s < 2.0 {
            let t = 2.0 - s;
            -0.5 * t * t
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn sigma(&self, dim: Dim) -> f64 {
        match dim {
            Dim::One => 1.0,
            Dim::Two => 15.0 / (7.0 * std::f64::consts::PI),
            Dim::Three => 3.0 / (2.0 * std::f64::consts::PI),
        }
    }
}

/// Wendland C2 kernel (Wendland 1995, in the form of Dehnen & Aly 2012); support `2h`.
/// Not used by the thesis; offered as the common modern alternative.
///
/// `q(s) = (1 − s/2)⁴ (2s + 1)` on `[0,2)`, 0 beyond.
/// `σ_1 = 3/4`, `σ_2 = 7/(4π)`, `σ_3 = 21/(16π)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const NAME: &'static str = "wendland-c2";

    #[inline(always)]
    fn support(&self) -> f64 {
        2.0
    }

    #[inline(always)]
    fn shape(&self, s: f64) -> f64 {
        if s < 2.0 {
            let t = 1.0 - 0.5 * s;
            let t2 = t * t;
            t2 * t2 * (2.0 * s + 1.0)
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn shape_ds(&self, s: f64) -> f64 {
        // d/ds [(1 − s/2)⁴ (2s + 1)] = −2(1 − s/2)³(2s + 1) + 2(1 − s/2)⁴ = −5 s (1 − s/2)³
        if s < 2.0 {
            let t = 1.0 - 0.5 * s;
            -5.0 * s * t * t * t
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn sigma(&self, dim: Dim) -> f64 {
        match dim {
            Dim::One => 0.75,
            Dim::Two => 7.0 / (4.0 * std::f64::consts::PI),
            Dim::Three => 21.0 / (16.0 * std::f64::consts::PI),
        }
    }
}

/// `∫ W dA` in 2D by the midpoint sum of `W(|x|, h)` over a Cartesian grid of spacing
/// `h / n_per_h` covering the support. An independent check of the normalisation that does not
/// rely on the kernel being piecewise polynomial (claim C1; the foundation report).
pub fn grid_integral_2d<K: Kernel>(k: K, h: f64, n_per_h: usize) -> f64 {
    let d = h / n_per_h as f64;
    let n = (k.support() * n_per_h as f64).ceil() as i64;
    let mut total = 0.0;
    for a in -n..n {
        let x = (a as f64 + 0.5) * d;
        for b in -n..n {
            let y = (b as f64 + 0.5) * d;
            total += k.w((x * x + y * y).sqrt(), h);
        }
    }
    total * d * d
}

/// The kernels a scene may name, for run-time selection at the top of a run. Hot loops are
/// generic over [`Kernel`]; this enum only picks which monomorphised path to enter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelChoice {
    /// [`QuinticSpline`] (thesis default).
    #[default]
    Quintic,
    /// [`CubicSpline`].
    Cubic,
    /// [`WendlandC2`].
    WendlandC2,
}

impl KernelChoice {
    /// Support radius in units of h of the chosen kernel.
    pub fn support(self) -> f64 {
        match self {
            KernelChoice::Quintic => QuinticSpline.support(),
            KernelChoice::Cubic => CubicSpline.support(),
            KernelChoice::WendlandC2 => WendlandC2.support(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_centre_value() {
        // q(0) = 3⁵ − 6·2⁵ + 15 = 66 (physics.md §1.1).
        assert_eq!(QuinticSpline.shape(0.0), 66.0);
        assert_eq!(QuinticSpline.shape_ds(0.0), 0.0);
    }

    #[test]
    fn branchless_quintic_equals_its_piecewise_definition_to_the_bit() {
        // The piecewise definition (physics.md §1.1), as written before the branches went.
        let p5 = |t: f64| t * t * (t * t) * t;
        let p4 = |t: f64| t * t * (t * t);
        let shape = |s: f64| {
            if s < 1.0 {
                p5(3.0 - s) - 6.0 * p5(2.0 - s) + 15.0 * p5(1.0 - s)
            } else if s < 2.0 {
                p5(3.0 - s) - 6.0 * p5(2.0 - s)
            } else if s < 3.0 {
                p5(3.0 - s)
            } else {
                0.0
            }
        };
        let shape_ds = |s: f64| {
            if s < 1.0 {
                -5.0 * p4(3.0 - s) + 30.0 * p4(2.0 - s) - 75.0 * p4(1.0 - s)
            } else if s < 2.0 {
                -5.0 * p4(3.0 - s) + 30.0 * p4(2.0 - s)
            } else if s < 3.0 {
                -5.0 * p4(3.0 - s)
            } else {
                0.0
            }
        };
        // A fine sweep, the knots and their neighbouring floats, and beyond the support.
        let mut s_values: Vec<f64> = (0..=400_000).map(|k| k as f64 * 1e-5).collect();
        for knot in [1.0f64, 2.0, 3.0] {
            s_values.extend([knot, knot.next_down(), knot.next_up()]);
        }
        for s in s_values {
            assert_eq!(
                QuinticSpline.shape(s).to_bits(),
                shape(s).to_bits(),
                "q({s})"
            );
            assert_eq!(
                QuinticSpline.shape_ds(s).to_bits(),
                shape_ds(s).to_bits(),
                "q'({s})"
            );
        }
    }

    #[test]
    fn wendland_derivative_closed_form() {
        // Central difference of the shape against the closed form −5 s (1 − s/2)³.
        for k in 1..40 {
            let s = 0.05 * k as f64;
            let d = 1e-6;
            let fd = (WendlandC2.shape(s + d) - WendlandC2.shape(s - d)) / (2.0 * d);
            assert!((fd - WendlandC2.shape_ds(s)).abs() < 1e-8, "s = {s}");
        }
    }
}
