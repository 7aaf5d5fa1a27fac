//! A Jacobi-preconditioned BiCGSTAB on the CSR matrices of the pressure Poisson equation and
//! the Helmholtz systems, parallel and deterministic: the same bits whatever the thread count.
//!
//! Every vector operation runs over fixed chunks of [`CHUNK`] rows. A matrix–vector product is
//! row by row (each row's sum in its column order, as [`Csr::mul`]); an inner product sums
//! each chunk in row order, then the chunk sums in chunk order. The chunks do not depend on
//! the thread pool, so neither does any sum: one thread and many give the same iterates.
//! (faer's `bicgstab`, which the solvers called before with `Par::Seq`, left the second core
//! idle in the solve that dominates an ISPH or implicit viscous step; a reduction split by the
//! thread count would have made the bits depend on it.)
//!
//! ## The iteration
//!
//! BiCGSTAB (van der Vorst 1992; Saad, *Iterative Methods for Sparse Linear Systems*, 2nd ed.,
//! Algorithm 7.7) with the right preconditioner `M = diag(A)`, so that the recurrence's
//! residual is the residual of `A x = b` itself:
//!
//! $$ r_0 = b - A x_0,\ \hat r = r_0,\ p_0 = r_0; \quad
//! \alpha = \frac{(\hat r, r)}{(\hat r, A M^{-1} p)},\ s = r - \alpha A M^{-1} p,\
//! \omega = \frac{(t, s)}{(t, t)},\ t = A M^{-1} s, $$
//!
//! $$ x \mathrel{+}= \alpha M^{-1} p + \omega M^{-1} s,\quad r = s - \omega t,\quad
//! p = r + \frac{(\hat r, r_{\rm new})}{(\hat r, r)}\frac{\alpha}{\omega}(p - \omega A M^{-1} p). $$
//!
//! It stops when `‖r‖₂ ≤ max(rel_tolerance ‖b‖₂, abs_tolerance)` (checked on `r₀`, on `s` and
//! on `r`), as faer's does. A zero or non-finite `(r̂, r)`, `(r̂, v)` or `(t, t)` is a
//! breakdown ([`KrylovError::Breakdown`]); the caller decides what to do (the PPE solver falls
//! back to sparse LU).

use crate::ppe::Csr;
use rayon::prelude::*;

/// Rows per chunk of every parallel vector operation. Fixed, so that the sums do not depend on
/// the thread count; large enough that a chunk's work (a few thousand multiply–adds) outweighs
/// its scheduling.
pub const CHUNK: usize = 1024;

/// Stopping rule and iteration cap of [`bicgstab_jacobi`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BicgstabParams {
    /// Relative tolerance on `‖b − A x‖₂/‖b‖₂` \[–\].
    pub rel_tolerance: f64,
    /// Absolute tolerance on `‖b − A x‖₂` (in the system's units; 0: none).
    pub abs_tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

/// What a converged solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BicgstabInfo {
    /// Iterations (0 when the initial guess already met the tolerance).
    pub iterations: usize,
    /// The recurrence's residual norm `‖r‖₂` at the stop.
    pub residual_norm: f64,
}

/// Why a solve stopped without converging.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum KrylovError {
    /// A zero or non-finite inner product in the recurrence.
    #[error("BiCGSTAB broke down at iteration {iterations}")]
    Breakdown {
        /// Iterations done.
        iterations: usize,
    },
    /// The iteration limit was reached.
    #[error(
        "BiCGSTAB did not converge in {iterations} iterations (residual norm {residual_norm:e})"
    )]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
        /// The recurrence's residual norm.
        residual_norm: f64,
    },
}

/// `(x, y) = Σ_k x_k y_k`, summed by fixed chunks (see the module documentation).
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    assert_eq!(x.len(), y.len());
    let partial: Vec<f64> = x
        .par_chunks(CHUNK)
        .zip(y.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>())
        .collect();
    partial.iter().sum()
}

/// The matrix as the iteration reads it: [`Csr`] with 32-bit column indices, a quarter less
/// memory traffic per entry (the products are bound by it, not by arithmetic: measured).
struct Csr32<'a> {
    row_ptr: &'a [usize],
    col: Vec<u32>,
    val: &'a [f64],
}

impl<'a> Csr32<'a> {
    fn new(a: &'a Csr) -> Self {
        assert!(a.n <= u32::MAX as usize, "fewer than 2^32 unknowns");
        Csr32 {
            row_ptr: &a.row_ptr,
            col: a.col.iter().map(|&c| c as u32).collect(),
            val: &a.val,
        }
    }

    /// Row `r` of `A x`, summed in the row's column order (as [`Csr::mul`]).
    #[inline]
    fn row_times(&self, r: usize, x: &[f64]) -> f64 {
        let (lo, hi) = (self.row_ptr[r], self.row_ptr[r + 1]);
        self.val[lo..hi]
            .iter()
            .zip(&self.col[lo..hi])
            .map(|(v, &c)| v * x[c as usize])
            .sum()
    }
}

/// `y = A x` and `(w, y)` in one pass over the matrix.
fn mul_dot(a: &Csr32, x: &[f64], y: &mut [f64], w: &[f64]) -> f64 {
    let partial: Vec<f64> = y
        .par_chunks_mut(CHUNK)
        .zip(w.par_chunks(CHUNK))
        .enumerate()
        .map(|(k, (y, w))| {
            let r0 = k * CHUNK;
            let mut acc = 0.0;
            for (i, (y_r, w_r)) in y.iter_mut().zip(w).enumerate() {
                *y_r = a.row_times(r0 + i, x);
                acc += w_r * *y_r;
            }
            acc
        })
        .collect();
    partial.iter().sum()
}

/// Solves `A x = b` by BiCGSTAB with the Jacobi right preconditioner, warm-started from `x`
/// (its entry value; zero it for a cold start). A zero diagonal entry is preconditioned by 1.
pub fn bicgstab_jacobi(
    a: &Csr,
    b: &[f64],
    x: &mut [f64],
    params: BicgstabParams,
) -> Result<BicgstabInfo, KrylovError> {
    let n = a.n;
    assert!(
        b.len() == n && x.len() == n,
        "vector lengths match the matrix"
    );
    let inv_diag: Vec<f64> = a
        .diagonal()
        .iter()
        .map(|&d| if d != 0.0 { 1.0 / d } else { 1.0 })
        .collect();
    let a32 = Csr32::new(a);
    let threshold = (params.rel_tolerance * dot(b, b).sqrt()).max(params.abs_tolerance);
    let zeros = || vec![0.0; n];
    let (mut r, mut p, mut v, mut s, mut t, mut p_hat, mut s_hat) = (
        zeros(),
        zeros(),
        zeros(),
        zeros(),
        zeros(),
        zeros(),
        zeros(),
    );
    // r = b − A x.
    r.par_chunks_mut(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .enumerate()
        .for_each(|(k, (r, b))| {
            for (i, (r_i, b_i)) in r.iter_mut().zip(b).enumerate() {
                *r_i = b_i - a32.row_times(k * CHUNK + i, x);
            }
        });
    let r0_squared = dot(&r, &r);
    let mut r_norm = r0_squared.sqrt();
    if !r_norm.is_finite() {
        return Err(KrylovError::Breakdown { iterations: 0 });
    }
    if r_norm <= threshold {
        return Ok(BicgstabInfo {
            iterations: 0,
            residual_norm: r_norm,
        });
    }
    let r_hat = r.clone();
    let (mut rho_old, mut alpha, mut omega) = (1.0_f64, 1.0_f64, 1.0_f64);
    // (r̂, r) of the coming iteration: ‖r₀‖² at the start, then from the r update's pass.
    let mut rho_next = r0_squared;
    let ok = |v: f64| v != 0.0 && v.is_finite();
    for k in 1..=params.max_iterations {
        let rho = rho_next;
        if !ok(rho) {
            return Err(KrylovError::Breakdown { iterations: k - 1 });
        }
        let beta = (rho / rho_old) * (alpha / omega);
        // p = r + β (p − ω v) and p̂ = M⁻¹ p.
        p.par_chunks_mut(CHUNK)
            .zip(p_hat.par_chunks_mut(CHUNK))
            .zip(r.par_chunks(CHUNK).zip(v.par_chunks(CHUNK)))
            .zip(inv_diag.par_chunks(CHUNK))
            .for_each(|(((p, p_hat), (r, v)), d)| {
                for i in 0..p.len() {
                    p[i] = r[i] + beta * (p[i] - omega * v[i]);
                    p_hat[i] = d[i] * p[i];
                }
            });
        let rv = mul_dot(&a32, &p_hat, &mut v, &r_hat);
        if !ok(rv) {
            return Err(KrylovError::Breakdown { iterations: k });
        }
        alpha = rho / rv;
        // s = r − α v, ŝ = M⁻¹ s, and ‖s‖².
        let ss: Vec<f64> = s
            .par_chunks_mut(CHUNK)
            .zip(s_hat.par_chunks_mut(CHUNK))
            .zip(r.par_chunks(CHUNK).zip(v.par_chunks(CHUNK)))
            .zip(inv_diag.par_chunks(CHUNK))
            .map(|(((s, s_hat), (r, v)), d)| {
                let mut acc = 0.0;
                for i in 0..s.len() {
                    s[i] = r[i] - alpha * v[i];
                    s_hat[i] = d[i] * s[i];
                    acc += s[i] * s[i];
                }
                acc
            })
            .collect();
        let s_norm = ss.iter().sum::<f64>().sqrt();
        if s_norm <= threshold {
            x.par_chunks_mut(CHUNK)
                .zip(p_hat.par_chunks(CHUNK))
                .for_each(|(x, p)| {
                    for (x, p) in x.iter_mut().zip(p) {
                        *x += alpha * p;
                    }
                });
            return Ok(BicgstabInfo {
                iterations: k,
                residual_norm: s_norm,
            });
        }
        // t = A ŝ with (t, s) and (t, t).
        let pairs: Vec<(f64, f64)> = t
            .par_chunks_mut(CHUNK)
            .zip(s.par_chunks(CHUNK))
            .enumerate()
            .map(|(c, (t, s))| {
                let (mut ts, mut tt) = (0.0, 0.0);
                for (i, (t_r, s_r)) in t.iter_mut().zip(s).enumerate() {
                    *t_r = a32.row_times(c * CHUNK + i, &s_hat);
                    ts += *t_r * s_r;
                    tt += *t_r * *t_r;
                }
                (ts, tt)
            })
            .collect();
        let (ts, tt) = pairs
            .iter()
            .fold((0.0, 0.0), |(a, b), &(c, d)| (a + c, b + d));
        if !ok(tt) {
            return Err(KrylovError::Breakdown { iterations: k });
        }
        omega = ts / tt;
        // x += α p̂ + ω ŝ; r = s − ω t, ‖r‖² and the next (r̂, r).
        let rr: Vec<(f64, f64)> = x
            .par_chunks_mut(CHUNK)
            .zip(r.par_chunks_mut(CHUNK))
            .zip(
                p_hat
                    .par_chunks(CHUNK)
                    .zip(s_hat.par_chunks(CHUNK))
                    .zip(s.par_chunks(CHUNK).zip(t.par_chunks(CHUNK))),
            )
            .zip(r_hat.par_chunks(CHUNK))
            .map(|(((x, r), ((p, sh), (s, t))), rh)| {
                let (mut rr, mut rhr) = (0.0, 0.0);
                for i in 0..x.len() {
                    x[i] += alpha * p[i] + omega * sh[i];
                    r[i] = s[i] - omega * t[i];
                    rr += r[i] * r[i];
                    rhr += rh[i] * r[i];
                }
                (rr, rhr)
            })
            .collect();
        let (r2, rhr) = rr.iter().fold((0.0, 0.0), |(a, b), &(c, d)| (a + c, b + d));
        r_norm = r2.sqrt();
        rho_next = rhr;
        if !r_norm.is_finite() || !ok(omega) {
            return Err(KrylovError::Breakdown { iterations: k });
        }
        if r_norm <= threshold {
            return Ok(BicgstabInfo {
                iterations: k,
                residual_norm: r_norm,
            });
        }
        rho_old = rho;
    }
    Err(KrylovError::NoConvergence {
        iterations: params.max_iterations,
        residual_norm: r_norm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ppe::{DenseLu, PpeSystem, PressureSolver};

    /// A nonsymmetric, diagonally dominant sparse matrix of `n` rows (a 1D convection–diffusion
    /// stencil with a long-range coupling), and a right-hand side.
    fn system(n: usize) -> (Csr, Vec<f64>) {
        let mut a = Csr {
            n,
            row_ptr: vec![0],
            col: vec![],
            val: vec![],
        };
        for r in 0..n {
            let mut row: Vec<(usize, f64)> = vec![(r, 4.0 + (r % 7) as f64 * 0.1)];
            if r > 0 {
                row.push((r - 1, -1.3));
            }
            if r + 1 < n {
                row.push((r + 1, -0.7));
            }
            if r + 37 < n {
                row.push((r + 37, -0.5));
            }
            if r >= 101 {
                row.push((r - 101, -0.4));
            }
            row.sort_by_key(|e| e.0);
            for (c, v) in row {
                a.col.push(c);
                a.val.push(v);
            }
            a.row_ptr.push(a.col.len());
        }
        let b = (0..n).map(|r| ((r * 7919) % 13) as f64 - 6.0).collect();
        (a, b)
    }

    const PARAMS: BicgstabParams = BicgstabParams {
        rel_tolerance: 1e-12,
        abs_tolerance: 0.0,
        max_iterations: 500,
    };

    /// The solution agrees with dense LU (the slow reference) to the tolerance's order.
    #[test]
    fn solves_as_dense_lu_does() {
        let (a, b) = system(600);
        let mut x = vec![0.0; a.n];
        let info = bicgstab_jacobi(&a, &b, &mut x, PARAMS).expect("converges");
        assert!(info.iterations > 1, "a real iteration ran");
        let sys = PpeSystem {
            a: a.clone(),
            rhs: b.clone(),
            ..Default::default()
        };
        let mut exact = vec![0.0; a.n];
        DenseLu.solve(&sys, &mut exact).expect("dense LU");
        let err = x
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let scale = exact.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.1, "a non-trivial solution");
        assert!(err < 1e-10 * scale, "max error {err:e} against {scale}");
        assert!(a.relative_residual(&x, &b) < 1e-11);
    }

    /// One, two and three threads give the same bits (rows of several chunks).
    #[test]
    fn the_iterates_do_not_depend_on_the_thread_count() {
        let (a, b) = system(5 * CHUNK + 17);
        let solve = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            pool.install(|| {
                let mut x = vec![0.0; a.n];
                let info = bicgstab_jacobi(&a, &b, &mut x, PARAMS).expect("converges");
                (x, info)
            })
        };
        let (x1, i1) = solve(1);
        assert!(i1.iterations > 1);
        for threads in [2, 3] {
            let (x, i) = solve(threads);
            assert_eq!(i, i1, "{threads} threads");
            assert!(
                x.iter().zip(&x1).all(|(a, b)| a.to_bits() == b.to_bits()),
                "{threads} threads: different bits"
            );
        }
    }

    /// The fixed-chunk inner product is the chunk sums of the serial sums, whatever the pool.
    #[test]
    fn dot_sums_by_fixed_chunks() {
        let x: Vec<f64> = (0..3 * CHUNK + 5).map(|k| 1.0 / (k as f64 + 1.0)).collect();
        let expected: f64 = x
            .chunks(CHUNK)
            .map(|c| c.iter().map(|v| v * v).sum::<f64>())
            .sum();
        assert_eq!(dot(&x, &x).to_bits(), expected.to_bits());
        assert_eq!(dot(&[], &[]), 0.0);
    }

    /// A warm start at the solution takes no iteration; the limit and a breakdown are reported.
    #[test]
    fn warm_start_limit_and_breakdown() {
        let (a, b) = system(300);
        let mut x = vec![0.0; a.n];
        bicgstab_jacobi(&a, &b, &mut x, PARAMS).expect("converges");
        let info = bicgstab_jacobi(
            &a,
            &b,
            &mut x,
            BicgstabParams {
                rel_tolerance: 1e-10,
                ..PARAMS
            },
        )
        .expect("converged already");
        assert_eq!(info.iterations, 0);
        let mut y = vec![0.0; a.n];
        let capped = bicgstab_jacobi(
            &a,
            &b,
            &mut y,
            BicgstabParams {
                max_iterations: 2,
                ..PARAMS
            },
        );
        assert!(matches!(
            capped,
            Err(KrylovError::NoConvergence { iterations: 2, .. })
        ));
        // A NaN in the right-hand side is a breakdown, not a result.
        let mut bad = b.clone();
        bad[3] = f64::NAN;
        let mut z = vec![0.0; a.n];
        assert!(matches!(
            bicgstab_jacobi(&a, &bad, &mut z, PARAMS),
            Err(KrylovError::Breakdown { .. })
        ));
    }
}
