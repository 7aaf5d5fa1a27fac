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
//!
//! For a symmetric positive definite matrix (the Helmholtz step's symmetric form,
//! [`crate::helmholtz`]) [`cg_jacobi_columns`] runs the Jacobi-preconditioned conjugate-gradient
//! method on the same chunks, with the same stopping rule and one product an iteration.
//!
//! Several right-hand sides of one matrix (the two velocity components of a Helmholtz step)
//! iterate side by side ([`bicgstab_jacobi_columns`]): each product reads the matrix once for
//! all of them, which is what the products are bound by, while every column keeps its own
//! scalars, stop and bits.

use crate::amg::Amg;
use crate::ppe::Csr;
use rayon::prelude::*;

/// Rows per chunk of every parallel vector operation. Fixed, so that the sums do not depend on
/// the thread count; large enough that a chunk's work (a few thousand multiply–adds) outweighs
/// its scheduling.
pub const CHUNK: usize = 1024;

/// Stopping rule and iteration cap of [`bicgstab_jacobi`] and [`cg_jacobi_columns`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KrylovParams {
    /// Relative tolerance on `‖b − A x‖₂/‖b‖₂` \[–\].
    pub rel_tolerance: f64,
    /// Absolute tolerance on `‖b − A x‖₂` (in the system's units; 0: none).
    pub abs_tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

/// What a converged solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KrylovInfo {
    /// Iterations (0 when the initial guess already met the tolerance).
    pub iterations: usize,
    /// The recurrence's residual norm `‖r‖₂` at the stop.
    pub residual_norm: f64,
}

/// Why a solve stopped without converging.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum KrylovError {
    /// A zero or non-finite inner product in the recurrence (for CG also a non-positive
    /// curvature `(p, A p) ≤ 0`: the matrix is not positive definite).
    #[error("the Krylov iteration broke down at iteration {iterations}")]
    Breakdown {
        /// Iterations done.
        iterations: usize,
    },
    /// The iteration limit was reached.
    #[error(
        "the Krylov iteration did not converge in {iterations} iterations (residual norm {residual_norm:e})"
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

    /// Row `r` of `A x`, summed in the row's column order (as [`Csr::mul`]). (Four partial
    /// sums per row were tried: no gain on two threads, where the products wait on memory;
    /// BENCHMARKS.md.)
    #[inline]
    fn row_times(&self, r: usize, x: &[f64]) -> f64 {
        let (lo, hi) = (self.row_ptr[r], self.row_ptr[r + 1]);
        self.val[lo..hi]
            .iter()
            .zip(&self.col[lo..hi])
            .map(|(v, &c)| v * x[c as usize])
            .sum()
    }

    /// Row `r` of `A x0` and of `A x1` in one pass over the row: each the bits of
    /// [`Csr32::row_times`] (the same products, added in the same order from the value `sum`
    /// starts from; tested).
    #[inline]
    fn row_times2(&self, r: usize, x0: &[f64], x1: &[f64]) -> (f64, f64) {
        let (lo, hi) = (self.row_ptr[r], self.row_ptr[r + 1]);
        let start: f64 = std::iter::empty::<f64>().sum();
        let (mut s0, mut s1) = (start, start);
        for (v, &c) in self.val[lo..hi].iter().zip(&self.col[lo..hi]) {
            s0 += v * x0[c as usize];
            s1 += v * x1[c as usize];
        }
        (s0, s1)
    }
}

/// `y_l = A x_l` for every column `l`, each row's entries read once for all columns (the
/// products are bound by reading the matrix), with two sums per column and chunk of
/// `f(w_l[r], y_l[r])` over the chunk's rows `r`, each from +0.0 in row order. Returns the sums
/// as `[column][chunk]`, the chunks in order.
fn products<F>(
    a: &Csr32,
    xs: &[&[f64]],
    ws: &[&[f64]],
    ys: &mut [&mut [f64]],
    f: F,
) -> Vec<Vec<(f64, f64)>>
where
    F: Fn(f64, f64) -> (f64, f64) + Sync,
{
    let cols = xs.len();
    assert!(
        cols == ys.len() && cols == ws.len(),
        "one output per column"
    );
    let n = a.row_ptr.len() - 1;
    let mut by_chunk: Vec<Vec<&mut [f64]>> = (0..n.div_ceil(CHUNK))
        .map(|_| Vec::with_capacity(cols))
        .collect();
    for y in ys.iter_mut() {
        assert_eq!(y.len(), n, "an output per row");
        for (k, c) in y.chunks_mut(CHUNK).enumerate() {
            by_chunk[k].push(c);
        }
    }
    let sums: Vec<Vec<(f64, f64)>> = by_chunk
        .into_par_iter()
        .enumerate()
        .map(|(k, mut ys)| {
            let r0 = k * CHUNK;
            let mut acc = vec![(0.0, 0.0); cols];
            let add = |l: usize, r: usize, y: f64, acc: &mut Vec<(f64, f64)>| {
                let (u, v) = f(ws[l][r], y);
                acc[l].0 += u;
                acc[l].1 += v;
            };
            let rows = ys.first().map_or(0, |y| y.len());
            for i in 0..rows {
                let r = r0 + i;
                if let [x0, x1] = xs {
                    let (y0, y1) = a.row_times2(r, x0, x1);
                    ys[0][i] = y0;
                    ys[1][i] = y1;
                    add(0, r, y0, &mut acc);
                    add(1, r, y1, &mut acc);
                } else {
                    for (l, x) in xs.iter().enumerate() {
                        let y = a.row_times(r, x);
                        ys[l][i] = y;
                        add(l, r, y, &mut acc);
                    }
                }
            }
            acc
        })
        .collect();
    (0..cols)
        .map(|l| sums.iter().map(|chunk| chunk[l]).collect())
        .collect()
}

/// A column of a side-by-side iteration: still iterating or not.
trait Live {
    fn live(&self) -> bool;
}

impl Live for Column<'_> {
    fn live(&self) -> bool {
        self.end.is_none()
    }
}

/// [`products`] for the columns still iterating: `pick` gives each column's operand `x`, the
/// second factor `w` of its sums and the output `y`. `None` when every column has stopped.
fn live_products<'c, T: Live, F>(
    a: &Csr32,
    cols: &'c mut [T],
    pick: fn(&'c mut T) -> (&'c [f64], &'c [f64], &'c mut [f64]),
    f: F,
) -> Option<Vec<Vec<(f64, f64)>>>
where
    F: Fn(f64, f64) -> (f64, f64) + Sync,
{
    let (mut xs, mut ws, mut ys) = (Vec::new(), Vec::new(), Vec::new());
    for c in cols.iter_mut().filter(|c| c.live()) {
        let (x, w, y) = pick(c);
        xs.push(x);
        ws.push(w);
        ys.push(y);
    }
    (!xs.is_empty()).then(|| products(a, &xs, &ws, &mut ys, f))
}

/// Solves `A x = b` by BiCGSTAB with the Jacobi right preconditioner, warm-started from `x`
/// (its entry value; zero it for a cold start). A zero diagonal entry is preconditioned by 1.
pub fn bicgstab_jacobi(
    a: &Csr,
    b: &[f64],
    x: &mut [f64],
    params: KrylovParams,
) -> Result<KrylovInfo, KrylovError> {
    bicgstab_jacobi_columns(a, &[b], &mut [x], params)
        .pop()
        .expect("one column")
}

/// One right-hand side's iteration (the scalars and vectors of the module documentation).
struct Column<'v> {
    b: &'v [f64],
    threshold: f64,
    r: Vec<f64>,
    r_hat: Vec<f64>,
    p: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
    t: Vec<f64>,
    p_hat: Vec<f64>,
    s_hat: Vec<f64>,
    rho: f64,
    rho_old: f64,
    rho_next: f64,
    alpha: f64,
    omega: f64,
    r_norm: f64,
    /// The column stopped on `s` this iteration: `x += α p̂` is still to be added.
    stopped_on_s: bool,
    /// Set when this column's iteration has ended.
    end: Option<Result<KrylovInfo, KrylovError>>,
}

/// [`bicgstab_jacobi`] for several right-hand sides of one matrix (the two velocity components
/// of a Helmholtz step): the columns iterate side by side, each matrix–vector product reading
/// the matrix once for all columns still iterating. Every column's iterates, stop and result
/// are those of its own [`bicgstab_jacobi`], bit for bit (each column's arithmetic is the same
/// sequence; tested).
pub fn bicgstab_jacobi_columns(
    a: &Csr,
    b: &[&[f64]],
    x: &mut [&mut [f64]],
    params: KrylovParams,
) -> Vec<Result<KrylovInfo, KrylovError>> {
    bicgstab_columns(a, b, x, params, Right::Jacobi)
}

/// Solves `A x = b` by BiCGSTAB with one V-cycle of the algebraic-multigrid hierarchy `amg`
/// (built from `a`) as the right preconditioner, warm-started from `x`: the iteration of
/// [`bicgstab_jacobi`] with `p̂ = M⁻¹ p` and `ŝ = M⁻¹ s` by [`Amg::apply`].
pub fn bicgstab_amg(
    a: &Csr,
    amg: &Amg,
    b: &[&[f64]],
    x: &mut [&mut [f64]],
    params: KrylovParams,
) -> Vec<Result<KrylovInfo, KrylovError>> {
    bicgstab_columns(a, b, x, params, Right::Amg(amg))
}

/// The right preconditioner `M` of [`bicgstab_columns`].
#[derive(Clone, Copy)]
enum Right<'a> {
    /// `M = diag(A)`, applied in the pass that forms `p` and `s`.
    Jacobi,
    /// One V-cycle of a multigrid hierarchy of `A`.
    Amg(&'a Amg),
}

/// BiCGSTAB for several right-hand sides of one matrix with the right preconditioner `pre`.
fn bicgstab_columns(
    a: &Csr,
    b: &[&[f64]],
    x: &mut [&mut [f64]],
    params: KrylovParams,
    pre: Right,
) -> Vec<Result<KrylovInfo, KrylovError>> {
    let n = a.n;
    check_columns(n, b, x);
    let inv_diag = match pre {
        Right::Jacobi => inverse_diagonal(a),
        Right::Amg(_) => vec![1.0; n],
    };
    let a32 = Csr32::new(a);
    let mut cols: Vec<Column> = b
        .iter()
        .map(|&b| Column {
            b,
            threshold: threshold(b, params),
            r: vec![0.0; n],
            r_hat: Vec::new(),
            p: vec![0.0; n],
            v: vec![0.0; n],
            s: vec![0.0; n],
            t: vec![0.0; n],
            p_hat: vec![0.0; n],
            s_hat: vec![0.0; n],
            rho: 0.0,
            rho_old: 1.0,
            rho_next: 0.0,
            alpha: 1.0,
            omega: 1.0,
            r_norm: 0.0,
            stopped_on_s: false,
            end: None,
        })
        .collect();
    let ok = |v: f64| v != 0.0 && v.is_finite();
    // r = b − A x (the product into r, then r = b − r).
    products_into(&a32, x, cols.iter_mut().map(|c| &mut c.r[..]).collect());
    for c in cols.iter_mut() {
        c.r.par_chunks_mut(CHUNK)
            .zip(c.b.par_chunks(CHUNK))
            .for_each(|(r, b)| {
                for (r_i, b_i) in r.iter_mut().zip(b) {
                    *r_i = b_i - *r_i;
                }
            });
        let r0_squared = dot(&c.r, &c.r);
        c.r_norm = r0_squared.sqrt();
        if !c.r_norm.is_finite() {
            c.end = Some(Err(KrylovError::Breakdown { iterations: 0 }));
        } else if c.r_norm <= c.threshold {
            c.end = Some(Ok(KrylovInfo {
                iterations: 0,
                residual_norm: c.r_norm,
            }));
        }
        c.r_hat = c.r.clone();
        // (r̂, r) of the coming iteration: ‖r₀‖² at the start, then from the r update's pass.
        c.rho_next = r0_squared;
    }
    for k in 1..=params.max_iterations {
        // p = r + β (p − ω v) and p̂ = M⁻¹ p.
        for c in cols.iter_mut().filter(|c| c.end.is_none()) {
            c.rho = c.rho_next;
            if !ok(c.rho) {
                c.end = Some(Err(KrylovError::Breakdown { iterations: k - 1 }));
                continue;
            }
            let beta = (c.rho / c.rho_old) * (c.alpha / c.omega);
            let omega = c.omega;
            c.p.par_chunks_mut(CHUNK)
                .zip(c.p_hat.par_chunks_mut(CHUNK))
                .zip(c.r.par_chunks(CHUNK).zip(c.v.par_chunks(CHUNK)))
                .zip(inv_diag.par_chunks(CHUNK))
                .for_each(|(((p, p_hat), (r, v)), d)| {
                    for i in 0..p.len() {
                        p[i] = r[i] + beta * (p[i] - omega * v[i]);
                        p_hat[i] = d[i] * p[i];
                    }
                });
            if let Right::Amg(m) = pre {
                m.apply(&c.p, &mut c.p_hat);
            }
        }
        // v = A p̂ with (r̂, v).
        let Some(rv) = live_products(
            &a32,
            &mut cols,
            |c| (&c.p_hat, &c.r_hat, &mut c.v),
            |r_hat, v| (r_hat * v, 0.0),
        ) else {
            break;
        };
        let mut rv = rv.into_iter();
        for c in cols.iter_mut().filter(|c| c.end.is_none()) {
            let partial: Vec<f64> = rv.next().expect("a column").iter().map(|s| s.0).collect();
            let rv: f64 = partial.iter().sum();
            if !ok(rv) {
                c.end = Some(Err(KrylovError::Breakdown { iterations: k }));
                continue;
            }
            c.alpha = c.rho / rv;
            let alpha = c.alpha;
            // s = r − α v, ŝ = M⁻¹ s, and ‖s‖².
            let ss: Vec<f64> =
                c.s.par_chunks_mut(CHUNK)
                    .zip(c.s_hat.par_chunks_mut(CHUNK))
                    .zip(c.r.par_chunks(CHUNK).zip(c.v.par_chunks(CHUNK)))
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
            if s_norm <= c.threshold {
                c.end = Some(Ok(KrylovInfo {
                    iterations: k,
                    residual_norm: s_norm,
                }));
                c.stopped_on_s = true;
            } else if let Right::Amg(m) = pre {
                m.apply(&c.s, &mut c.s_hat);
            }
        }
        // The columns that stopped on s: x += α p̂.
        for (c, x) in cols.iter_mut().zip(x.iter_mut()) {
            if std::mem::take(&mut c.stopped_on_s) {
                let alpha = c.alpha;
                x.par_chunks_mut(CHUNK)
                    .zip(c.p_hat.par_chunks(CHUNK))
                    .for_each(|(x, p)| {
                        for (x, p) in x.iter_mut().zip(p) {
                            *x += alpha * p;
                        }
                    });
            }
        }
        // t = A ŝ with (t, s) and (t, t).
        let Some(tt) = live_products(
            &a32,
            &mut cols,
            |c| (&c.s_hat, &c.s, &mut c.t),
            |s, t| (t * s, t * t),
        ) else {
            break;
        };
        let mut tt = tt.into_iter();
        for (c, x) in cols.iter_mut().zip(x.iter_mut()) {
            if c.end.is_some() {
                continue;
            }
            let (ts, tt) = tt
                .next()
                .expect("a column")
                .iter()
                .fold((0.0, 0.0), |(a, b), &(c, d)| (a + c, b + d));
            if !ok(tt) {
                c.end = Some(Err(KrylovError::Breakdown { iterations: k }));
                continue;
            }
            c.omega = ts / tt;
            let (alpha, omega) = (c.alpha, c.omega);
            // x += α p̂ + ω ŝ; r = s − ω t, ‖r‖² and the next (r̂, r).
            let rr: Vec<(f64, f64)> = x
                .par_chunks_mut(CHUNK)
                .zip(c.r.par_chunks_mut(CHUNK))
                .zip(
                    c.p_hat
                        .par_chunks(CHUNK)
                        .zip(c.s_hat.par_chunks(CHUNK))
                        .zip(c.s.par_chunks(CHUNK).zip(c.t.par_chunks(CHUNK))),
                )
                .zip(c.r_hat.par_chunks(CHUNK))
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
            c.r_norm = r2.sqrt();
            c.rho_next = rhr;
            if !c.r_norm.is_finite() || !ok(c.omega) {
                c.end = Some(Err(KrylovError::Breakdown { iterations: k }));
            } else if c.r_norm <= c.threshold {
                c.end = Some(Ok(KrylovInfo {
                    iterations: k,
                    residual_norm: c.r_norm,
                }));
            } else {
                c.rho_old = c.rho;
            }
        }
    }
    cols.into_iter()
        .map(|c| outcome(c.end, c.r_norm, params))
        .collect()
}

/// Panics unless every right-hand side and iterate has `n` entries and they pair up.
fn check_columns(n: usize, b: &[&[f64]], x: &[&mut [f64]]) {
    assert!(
        b.len() == x.len()
            && b.iter()
                .zip(x.iter())
                .all(|(b, x)| b.len() == n && x.len() == n),
        "vector lengths match the matrix"
    );
}

/// The residual norm a column stops at: `max(rel_tolerance ‖b‖₂, abs_tolerance)`.
fn threshold(b: &[f64], params: KrylovParams) -> f64 {
    (params.rel_tolerance * dot(b, b).sqrt()).max(params.abs_tolerance)
}

/// `y_l = A x_l` for every column (the first step of `r₀ = b − A x₀`).
fn products_into(a: &Csr32, x: &[&mut [f64]], mut ys: Vec<&mut [f64]>) {
    let xs: Vec<&[f64]> = x.iter().map(|x| &**x).collect();
    products(a, &xs, &xs, &mut ys, |_, _| (0.0, 0.0));
}

/// A column's result: how its iteration ended, or the iteration limit with its last residual.
fn outcome(
    end: Option<Result<KrylovInfo, KrylovError>>,
    r_norm: f64,
    params: KrylovParams,
) -> Result<KrylovInfo, KrylovError> {
    end.unwrap_or(Err(KrylovError::NoConvergence {
        iterations: params.max_iterations,
        residual_norm: r_norm,
    }))
}

/// The inverse of `a`'s diagonal, a zero entry preconditioned by 1.
fn inverse_diagonal(a: &Csr) -> Vec<f64> {
    a.diagonal()
        .iter()
        .map(|&d| if d != 0.0 { 1.0 / d } else { 1.0 })
        .collect()
}

/// One right-hand side's conjugate-gradient iteration.
struct CgColumn<'v> {
    b: &'v [f64],
    threshold: f64,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    /// `(r, z)` of the current residual.
    rz: f64,
    r_norm: f64,
    end: Option<Result<KrylovInfo, KrylovError>>,
}

impl Live for CgColumn<'_> {
    fn live(&self) -> bool {
        self.end.is_none()
    }
}

/// Solves `A x_l = b_l` for every column `l` by the conjugate-gradient method with the Jacobi
/// preconditioner `M = diag(A)` (Saad, *Iterative Methods for Sparse Linear Systems*, 2nd ed.,
/// Algorithm 9.1), warm-started from `x_l`, for a **symmetric positive definite** `A`:
///
/// $$ r_0 = b - A x_0,\ z_0 = M^{-1} r_0,\ p_0 = z_0;\quad
/// \alpha = \frac{(r, z)}{(p, A p)},\ x \mathrel{+}= \alpha p,\ r \mathrel{-}= \alpha A p,\
/// z = M^{-1} r,\ p = z + \frac{(r, z)_{\rm new}}{(r, z)} p. $$
///
/// One matrix–vector product an iteration (BiCGSTAB takes two), read once for all columns still
/// iterating; the stopping rule is [`bicgstab_jacobi`]'s, `‖r‖₂ ≤ max(rel_tolerance ‖b‖₂,
/// abs_tolerance)` on the recurrence's residual, checked on `r₀` and after every update. A
/// curvature `(p, A p)` that is not positive (`A` not positive definite), or any non-finite
/// scalar, is a breakdown. Sums by fixed chunks as everywhere in this module: the same bits for
/// every thread count, and every column the bits of its own solve (tested).
pub fn cg_jacobi_columns(
    a: &Csr,
    b: &[&[f64]],
    x: &mut [&mut [f64]],
    params: KrylovParams,
) -> Vec<Result<KrylovInfo, KrylovError>> {
    let n = a.n;
    check_columns(n, b, x);
    let inv_diag = inverse_diagonal(a);
    let a32 = Csr32::new(a);
    let mut cols: Vec<CgColumn> = b
        .iter()
        .map(|&b| CgColumn {
            b,
            threshold: threshold(b, params),
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
            rz: 0.0,
            r_norm: 0.0,
            end: None,
        })
        .collect();
    // r = b − A x (the product into r, then r = b − r), z = p = M⁻¹ r, ‖r‖² and (r, z).
    products_into(&a32, x, cols.iter_mut().map(|c| &mut c.r[..]).collect());
    for c in cols.iter_mut() {
        let sums: Vec<(f64, f64)> =
            c.r.par_chunks_mut(CHUNK)
                .zip(c.z.par_chunks_mut(CHUNK).zip(c.p.par_chunks_mut(CHUNK)))
                .zip(c.b.par_chunks(CHUNK).zip(inv_diag.par_chunks(CHUNK)))
                .map(|((r, (z, p)), (b, d))| {
                    let (mut rr, mut rz) = (0.0, 0.0);
                    for i in 0..r.len() {
                        r[i] = b[i] - r[i];
                        z[i] = d[i] * r[i];
                        p[i] = z[i];
                        rr += r[i] * r[i];
                        rz += r[i] * z[i];
                    }
                    (rr, rz)
                })
                .collect();
        let (rr, rz) = sums
            .iter()
            .fold((0.0, 0.0), |(a, b), &(c, d)| (a + c, b + d));
        c.r_norm = rr.sqrt();
        c.rz = rz;
        if !c.r_norm.is_finite() || !rz.is_finite() {
            c.end = Some(Err(KrylovError::Breakdown { iterations: 0 }));
        } else if c.r_norm <= c.threshold {
            c.end = Some(Ok(KrylovInfo {
                iterations: 0,
                residual_norm: c.r_norm,
            }));
        }
    }
    for k in 1..=params.max_iterations {
        // q = A p with (p, q).
        let Some(pq) = live_products(
            &a32,
            &mut cols,
            |c| (&c.p, &c.p, &mut c.q),
            |p, q| (p * q, 0.0),
        ) else {
            break;
        };
        let mut pq = pq.into_iter();
        for (c, x) in cols.iter_mut().zip(x.iter_mut()) {
            if c.end.is_some() {
                continue;
            }
            let pq: f64 = pq.next().expect("a column").iter().map(|s| s.0).sum();
            if !(pq > 0.0 && pq.is_finite()) {
                c.end = Some(Err(KrylovError::Breakdown { iterations: k }));
                continue;
            }
            let alpha = c.rz / pq;
            // x += α p, r −= α q, z = M⁻¹ r, ‖r‖² and the new (r, z).
            let sums: Vec<(f64, f64)> = x
                .par_chunks_mut(CHUNK)
                .zip(c.r.par_chunks_mut(CHUNK).zip(c.z.par_chunks_mut(CHUNK)))
                .zip(c.p.par_chunks(CHUNK).zip(c.q.par_chunks(CHUNK)))
                .zip(inv_diag.par_chunks(CHUNK))
                .map(|(((x, (r, z)), (p, q)), d)| {
                    let (mut rr, mut rz) = (0.0, 0.0);
                    for i in 0..x.len() {
                        x[i] += alpha * p[i];
                        r[i] -= alpha * q[i];
                        z[i] = d[i] * r[i];
                        rr += r[i] * r[i];
                        rz += r[i] * z[i];
                    }
                    (rr, rz)
                })
                .collect();
            let (rr, rz) = sums
                .iter()
                .fold((0.0, 0.0), |(a, b), &(c, d)| (a + c, b + d));
            c.r_norm = rr.sqrt();
            if !c.r_norm.is_finite() || !rz.is_finite() || c.rz == 0.0 {
                c.end = Some(Err(KrylovError::Breakdown { iterations: k }));
                continue;
            }
            if c.r_norm <= c.threshold {
                c.end = Some(Ok(KrylovInfo {
                    iterations: k,
                    residual_norm: c.r_norm,
                }));
                continue;
            }
            // p = z + β p.
            let beta = rz / c.rz;
            c.rz = rz;
            c.p.par_chunks_mut(CHUNK)
                .zip(c.z.par_chunks(CHUNK))
                .for_each(|(p, z)| {
                    for (p, z) in p.iter_mut().zip(z) {
                        *p = z + beta * *p;
                    }
                });
        }
    }
    cols.into_iter()
        .map(|c| outcome(c.end, c.r_norm, params))
        .collect()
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

    const PARAMS: KrylovParams = KrylovParams {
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

    /// Two columns side by side give each column the bits of its own solve, also when they
    /// stop at different iterations (one starts at its solution, one on a harder right-hand
    /// side), on one thread and on three.
    #[test]
    fn columns_side_by_side_have_the_bits_of_their_own_solves() {
        let (a, b0) = system(3 * CHUNK + 211);
        let b1: Vec<f64> = (0..a.n)
            .map(|r| ((r * 31) % 17) as f64 * 0.25 - 2.0)
            .collect();
        let warm: Vec<f64> = (0..a.n).map(|r| 1e-3 * (r % 5) as f64).collect();
        let mut solved = vec![0.0; a.n];
        bicgstab_jacobi(&a, &b1, &mut solved, PARAMS).expect("converges");
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            pool.install(|| {
                for (b, guess) in [
                    ([&b0[..], &b1[..]], [&warm[..], &warm[..]]),
                    ([&b0[..], &b1[..]], [&warm[..], &solved[..]]),
                ] {
                    let mut singles: Vec<(Vec<f64>, Result<KrylovInfo, KrylovError>)> = vec![];
                    for k in 0..2 {
                        let mut x = guess[k].to_vec();
                        let info = bicgstab_jacobi(&a, b[k], &mut x, PARAMS);
                        singles.push((x, info));
                    }
                    let (mut x0, mut x1) = (guess[0].to_vec(), guess[1].to_vec());
                    let both =
                        bicgstab_jacobi_columns(&a, &b, &mut [&mut x0[..], &mut x1[..]], PARAMS);
                    assert_eq!(both.len(), 2);
                    for (k, x) in [x0, x1].iter().enumerate() {
                        assert_eq!(both[k], singles[k].1, "column {k}, {threads} threads");
                        assert!(
                            x.iter()
                                .zip(&singles[k].0)
                                .all(|(a, b)| a.to_bits() == b.to_bits()),
                            "column {k}, {threads} threads: different bits"
                        );
                    }
                    let its: Vec<usize> = both
                        .iter()
                        .map(|r| r.as_ref().unwrap().iterations)
                        .collect();
                    assert!(its[0] > 1, "a real iteration ran: {its:?}");
                }
            });
        }
        // The second pair's second column starts at its solution: it stops at once while the
        // first iterates, which is the case the side-by-side bookkeeping must get right.
        let mut x = solved.clone();
        let info = bicgstab_jacobi(
            &a,
            &b1,
            &mut x,
            KrylovParams {
                rel_tolerance: 1e-10,
                ..PARAMS
            },
        );
        assert_eq!(info.expect("converged").iterations, 0);
    }

    /// The two-column row product has the bits of the one-column one (rows with and without
    /// entries, negative zeros among the values).
    #[test]
    fn the_two_column_row_product_has_the_one_column_bits() {
        let (mut a, _) = system(200);
        a.val[5] = -0.0;
        let a32 = Csr32::new(&a);
        let x0: Vec<f64> = (0..a.n).map(|r| (r as f64 * 0.37).sin()).collect();
        let x1: Vec<f64> = (0..a.n)
            .map(|r| {
                if r % 3 == 0 {
                    -0.0
                } else {
                    1.0 / (r as f64 + 0.5)
                }
            })
            .collect();
        for r in 0..a.n {
            let (y0, y1) = a32.row_times2(r, &x0, &x1);
            assert_eq!(y0.to_bits(), a32.row_times(r, &x0).to_bits(), "row {r}");
            assert_eq!(y1.to_bits(), a32.row_times(r, &x1).to_bits(), "row {r}");
        }
        let empty = Csr {
            n: 1,
            row_ptr: vec![0, 0],
            col: vec![],
            val: vec![],
        };
        let e32 = Csr32::new(&empty);
        let (y0, y1) = e32.row_times2(0, &[1.0], &[2.0]);
        assert_eq!(
            (y0.to_bits(), y1.to_bits()),
            (
                e32.row_times(0, &[1.0]).to_bits(),
                e32.row_times(0, &[2.0]).to_bits()
            )
        );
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
            KrylovParams {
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
            KrylovParams {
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

    /// A symmetric positive definite sparse matrix of `n` rows (a 1D diffusion stencil with a
    /// long-range coupling, diagonally dominant), and a right-hand side.
    fn spd_system(n: usize) -> (Csr, Vec<f64>) {
        let mut a = Csr {
            n,
            row_ptr: vec![0],
            col: vec![],
            val: vec![],
        };
        let couple = |r: usize, c: usize| -0.3 - 0.1 * ((r.min(c) * 7 + r.max(c)) % 5) as f64;
        for r in 0..n {
            let mut row: Vec<(usize, f64)> = vec![];
            let mut off = 0.0;
            for c in [r.wrapping_sub(1), r + 1, r.wrapping_sub(37), r + 37] {
                if c < n {
                    row.push((c, couple(r, c)));
                    off += couple(r, c).abs();
                }
            }
            row.push((r, off + 0.05 + (r % 3) as f64 * 0.01));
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

    fn cg(
        a: &Csr,
        b: &[f64],
        x: &mut [f64],
        params: KrylovParams,
    ) -> Result<KrylovInfo, KrylovError> {
        cg_jacobi_columns(a, &[b], &mut [x], params)
            .pop()
            .expect("one column")
    }

    /// CG's solution agrees with dense LU (the slow reference), in fewer matrix–vector
    /// products than BiCGSTAB takes on the same symmetric system; the matrix is symmetric.
    #[test]
    fn cg_solves_as_dense_lu_does() {
        let (a, b) = spd_system(700);
        let dense = a.to_dense();
        for r in 0..a.n {
            for c in 0..a.n {
                assert_eq!(dense[r * a.n + c], dense[c * a.n + r], "symmetric");
            }
        }
        let mut x = vec![0.0; a.n];
        let info = cg(&a, &b, &mut x, PARAMS).expect("converges");
        assert!(info.iterations > 10, "a real iteration ran: {info:?}");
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
        assert!(err < 1e-9 * scale, "max error {err:e} against {scale}");
        assert!(a.relative_residual(&x, &b) < 1e-11);
        let mut y = vec![0.0; a.n];
        let bi = bicgstab_jacobi(&a, &b, &mut y, PARAMS).expect("converges");
        assert!(
            info.iterations < 2 * bi.iterations,
            "CG {} products, BiCGSTAB {}",
            info.iterations,
            2 * bi.iterations
        );
    }

    /// CG: one, two and three threads give the same bits; two columns side by side give each
    /// the bits of its own solve, also when one starts at its solution.
    #[test]
    fn cg_bits_do_not_depend_on_threads_or_columns() {
        let (a, b0) = spd_system(4 * CHUNK + 33);
        let b1: Vec<f64> = (0..a.n)
            .map(|r| ((r * 31) % 17) as f64 * 0.25 - 2.0)
            .collect();
        let mut solved = vec![0.0; a.n];
        cg(&a, &b1, &mut solved, PARAMS).expect("converges");
        let run = |threads: usize, guess1: &[f64]| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            pool.install(|| {
                let (mut x0, mut x1) = (vec![0.0; a.n], guess1.to_vec());
                let both =
                    cg_jacobi_columns(&a, &[&b0, &b1], &mut [&mut x0[..], &mut x1[..]], PARAMS);
                let mut s0 = vec![0.0; a.n];
                let single = cg(&a, &b0, &mut s0, PARAMS);
                (x0, x1, both, s0, single)
            })
        };
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        let zero = vec![0.0; a.n];
        let (x0_1, x1_1, both_1, s0_1, single_1) = run(1, &zero);
        assert!(both_1[0].as_ref().unwrap().iterations > 10);
        assert_eq!(both_1[0], single_1);
        assert_eq!(bits(&x0_1), bits(&s0_1), "column 0 against its own solve");
        for threads in [2, 3] {
            let (x0, x1, both, _, _) = run(threads, &zero);
            assert_eq!(both, both_1, "{threads} threads");
            assert_eq!(bits(&x0), bits(&x0_1), "{threads} threads");
            assert_eq!(bits(&x1), bits(&x1_1), "{threads} threads");
        }
        // The second column starts at its solution (to 1e-12; asked for 1e-10): it stops at
        // once while the first iterates, and the first keeps its bits.
        let loose = KrylovParams {
            rel_tolerance: 1e-10,
            ..PARAMS
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let (x0, both) = pool.install(|| {
            let (mut x0, mut x1) = (vec![0.0; a.n], solved.clone());
            let both = cg_jacobi_columns(&a, &[&b0, &b1], &mut [&mut x0[..], &mut x1[..]], loose);
            (x0, both)
        });
        assert_eq!(both[1].as_ref().unwrap().iterations, 0);
        let mut s0 = vec![0.0; a.n];
        let single = cg(&a, &b0, &mut s0, loose);
        assert_eq!(both[0], single);
        assert!(single.unwrap().iterations > 10);
        assert_eq!(bits(&x0), bits(&s0));
    }

    /// CG reports an indefinite matrix as a breakdown, the limit as no convergence, a NaN as a
    /// breakdown.
    #[test]
    fn cg_breakdown_and_limit() {
        let (mut a, b) = spd_system(300);
        let mut y = vec![0.0; a.n];
        assert!(matches!(
            cg(
                &a,
                &b,
                &mut y,
                KrylovParams {
                    max_iterations: 2,
                    ..PARAMS
                }
            ),
            Err(KrylovError::NoConvergence { iterations: 2, .. })
        ));
        let mut bad = b.clone();
        bad[3] = f64::NAN;
        let mut z = vec![0.0; a.n];
        assert!(matches!(
            cg(&a, &bad, &mut z, PARAMS),
            Err(KrylovError::Breakdown { .. })
        ));
        // Negate the diagonal of every other row: an indefinite symmetric matrix.
        for r in (0..a.n).step_by(2) {
            for k in a.row_ptr[r]..a.row_ptr[r + 1] {
                if a.col[k] == r {
                    a.val[k] = -a.val[k];
                }
            }
        }
        let mut w = vec![0.0; a.n];
        assert!(matches!(
            cg(&a, &b, &mut w, PARAMS),
            Err(KrylovError::Breakdown { .. })
        ));
    }
}
