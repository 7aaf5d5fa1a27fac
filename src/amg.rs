//! Classical (Ruge–Stüben) algebraic multigrid, one V-cycle as the right preconditioner of
//! BiCGSTAB on the pressure Poisson equation ([`crate::krylov::bicgstab_amg`]).
//!
//! Why: Jacobi-preconditioned BiCGSTAB needs 49, 119 and 187 iterations on the benchmark die's
//! PPE at ny = 10, 20 and 40 (413 from the run's warm start), and the solve is 88 % of an ISPH
//! step at ny = 40; a Ruge–Stüben V-cycle keeps the count at 6–7 on the same matrices
//! (verification/BENCHMARKS.md, "What algebraic multigrid would buy, counted"). No maintained
//! crate fitted: faer has no multigrid, and the Rust AMG codes found bring their own sparse
//! and dense array stacks. This one is about 500 lines on [`Csr`], serial where the order
//! matters and parallel by fixed chunks elsewhere, so its bits do not depend on the thread
//! count.
//!
//! ## Setup (Stüben, *A review of algebraic multigrid*, J. Comput. Appl. Math. 128, 2001, §A.7;
//! Briggs, Henson & McCormick, *A Multigrid Tutorial*, 2nd ed., ch. 8)
//!
//! On each level, from the finest:
//! 1. **Strength.** Point i depends strongly on j ≠ i when
//!    $|a_{ij}| \ge \theta \max_{k \ne i} |a_{ik}|$ ([`AmgParams::strength`], θ = 0.25).
//! 2. **Coarse points** by the first pass of Ruge and Stüben: the undecided point that most
//!    undecided points depend on strongly (its measure λ, ties to the lowest index) becomes C;
//!    the undecided points that depend on it become F, and each point they depend on gains 1;
//!    each point it depends on loses 1. A point with no strong connection either way is F.
//! 3. **Direct interpolation.** An F point i takes its value from its strong C neighbours
//!    $C_i$, the negative and positive off-diagonal sums scaled separately:
//!    $$ w_{ij} = -\alpha_i \frac{a_{ij}}{a_{ii}}\ (a_{ij} < 0),\qquad
//!    w_{ij} = -\beta_i \frac{a_{ij}}{a_{ii}}\ (a_{ij} > 0),\qquad
//!    \alpha_i = \frac{\sum_{k \ne i} a_{ik}^-}{\sum_{k \in C_i} a_{ik}^-},\
//!    \beta_i = \frac{\sum_{k \ne i} a_{ik}^+}{\sum_{k \in C_i} a_{ik}^+}, $$
//!    and when no C neighbour is positive the positive sum joins the diagonal (signs taken
//!    relative to $a_{ii}$'s). A C point copies its coarse value.
//! 4. **Galerkin coarse operator** $A_c = P^T A P$ (restriction $R = P^T$).
//!
//! It stops at [`AmgParams::max_coarse`] unknowns or [`AmgParams::max_levels`] levels, or when
//! a level coarsens by less than a tenth; the coarsest level is solved by dense LU (nalgebra).
//!
//! ## The cycle
//!
//! $z = M^{-1} r$ is one V-cycle from $z = 0$: on each level `pre_sweeps` forward Gauss–Seidel
//! sweeps, the residual restricted, the coarse correction interpolated and added, then
//! `post_sweeps` backward sweeps. The sweeps are *hybrid* Gauss–Seidel: within each fixed chunk
//! of [`CHUNK`] rows a true Gauss–Seidel sweep, between chunks the previous sweep's values
//! (block Jacobi across chunks), so that chunks run in parallel and the result does not depend
//! on the thread count. On a level of at most [`CHUNK`] rows it is exact Gauss–Seidel.

use crate::krylov::CHUNK;
use crate::ppe::Csr;
use rayon::prelude::*;

/// The hierarchy's settings. The defaults are PyAMG's `ruge_stuben_solver` defaults except the
/// interpolation (direct, not classical: the same iteration counts on the die's PPE, measured)
/// and the smoother (one hybrid Gauss–Seidel sweep each way).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmgParams {
    /// Strength threshold θ \[–\]. Default 0.25.
    pub strength: f64,
    /// A level of at most this many unknowns is the coarsest, solved by dense LU. Default 100.
    pub max_coarse: usize,
    /// Most levels, the finest included. Default 12.
    pub max_levels: usize,
    /// Forward Gauss–Seidel sweeps before the coarse correction. Default 1.
    pub pre_sweeps: usize,
    /// Backward Gauss–Seidel sweeps after it. Default 1.
    pub post_sweeps: usize,
}

impl Default for AmgParams {
    fn default() -> Self {
        AmgParams {
            strength: 0.25,
            max_coarse: 100,
            max_levels: 12,
            pre_sweeps: 1,
            post_sweeps: 1,
        }
    }
}

/// A rectangular sparse matrix, rows in compressed form with 32-bit column indices sorted within
/// each row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sparse {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Row `r` holds entries `row_ptr[r]..row_ptr[r + 1]`.
    pub row_ptr: Vec<usize>,
    /// Column of each entry.
    pub col: Vec<u32>,
    /// Value of each entry.
    pub val: Vec<f64>,
}

impl Sparse {
    /// The square matrix `a` with 32-bit column indices.
    pub fn from_csr(a: &Csr) -> Self {
        assert!(a.n <= u32::MAX as usize, "fewer than 2^32 unknowns");
        Sparse {
            rows: a.n,
            cols: a.n,
            row_ptr: a.row_ptr.clone(),
            col: a.col.iter().map(|&c| c as u32).collect(),
            val: a.val.clone(),
        }
    }

    fn row(&self, r: usize) -> (&[u32], &[f64]) {
        let (lo, hi) = (self.row_ptr[r], self.row_ptr[r + 1]);
        (&self.col[lo..hi], &self.val[lo..hi])
    }

    /// Number of stored entries.
    pub fn nonzeros(&self) -> usize {
        self.val.len()
    }

    /// `y = A x`, row by row in each row's column order.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        assert!(x.len() == self.cols && y.len() == self.rows);
        y.par_chunks_mut(CHUNK).enumerate().for_each(|(k, y)| {
            for (i, y) in y.iter_mut().enumerate() {
                let (c, v) = self.row(k * CHUNK + i);
                *y = v.iter().zip(c).map(|(v, &c)| v * x[c as usize]).sum();
            }
        });
    }

    /// The transpose (entries of each row in increasing column order).
    pub fn transpose(&self) -> Sparse {
        let mut count = vec![0usize; self.cols + 1];
        for &c in &self.col {
            count[c as usize + 1] += 1;
        }
        for k in 0..self.cols {
            count[k + 1] += count[k];
        }
        let row_ptr = count.clone();
        let mut next = count;
        let mut col = vec![0u32; self.nonzeros()];
        let mut val = vec![0.0; self.nonzeros()];
        for r in 0..self.rows {
            let (c, v) = self.row(r);
            for (&c, &v) in c.iter().zip(v) {
                let k = &mut next[c as usize];
                col[*k] = r as u32;
                val[*k] = v;
                *k += 1;
            }
        }
        Sparse {
            rows: self.cols,
            cols: self.rows,
            row_ptr,
            col,
            val,
        }
    }

    /// The product `self · b`, row by row: row r of the result accumulates
    /// $\sum_k a_{rk} b_{k\cdot}$ in the order of row r's entries, its columns in the order they
    /// first appear, then (when `sorted`) by column. Rows are independent, so the result does
    /// not depend on the thread count.
    pub fn matmul(&self, b: &Sparse, sorted: bool) -> Sparse {
        assert_eq!(self.cols, b.rows, "inner dimensions agree");
        const ROWS: usize = 4 * CHUNK;
        let blocks: Vec<(Vec<usize>, Vec<u32>, Vec<f64>)> = (0..self.rows.div_ceil(ROWS))
            .into_par_iter()
            .map(|blk| {
                let mut slot = vec![u32::MAX; b.cols];
                let (mut lens, mut col, mut val) = (Vec::new(), Vec::new(), Vec::new());
                let mut row_cols: Vec<u32> = Vec::new();
                let mut row_vals: Vec<f64> = Vec::new();
                for r in blk * ROWS..((blk + 1) * ROWS).min(self.rows) {
                    row_cols.clear();
                    row_vals.clear();
                    let (ac, av) = self.row(r);
                    for (&k, &a) in ac.iter().zip(av) {
                        let (bc, bv) = b.row(k as usize);
                        for (&j, &bkj) in bc.iter().zip(bv) {
                            let s = &mut slot[j as usize];
                            if *s == u32::MAX {
                                *s = row_cols.len() as u32;
                                row_cols.push(j);
                                row_vals.push(a * bkj);
                            } else {
                                row_vals[*s as usize] += a * bkj;
                            }
                        }
                    }
                    let mut order: Vec<usize> = (0..row_cols.len()).collect();
                    if sorted {
                        order.sort_unstable_by_key(|&q| row_cols[q]);
                    }
                    for &q in &order {
                        slot[row_cols[q] as usize] = u32::MAX;
                        col.push(row_cols[q]);
                        val.push(row_vals[q]);
                    }
                    lens.push(row_cols.len());
                }
                (lens, col, val)
            })
            .collect();
        let mut row_ptr = Vec::with_capacity(self.rows + 1);
        row_ptr.push(0);
        let (mut col, mut val) = (Vec::new(), Vec::new());
        for (lens, c, v) in blocks {
            for l in lens {
                row_ptr.push(row_ptr.last().expect("a start") + l);
            }
            col.extend(c);
            val.extend(v);
        }
        Sparse {
            rows: self.rows,
            cols: b.cols,
            row_ptr,
            col,
            val,
        }
    }

    /// The diagonal (0 where a row has none).
    fn diagonal(&self) -> Vec<f64> {
        (0..self.rows)
            .map(|r| {
                let (c, v) = self.row(r);
                c.iter()
                    .position(|&c| c as usize == r)
                    .map_or(0.0, |q| v[q])
            })
            .collect()
    }

    /// Row-major dense copy.
    fn to_dense(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.rows * self.cols];
        for r in 0..self.rows {
            let (c, v) = self.row(r);
            for (&c, &v) in c.iter().zip(v) {
                d[r * self.cols + c as usize] += v;
            }
        }
        d
    }
}

/// One level of the hierarchy: its operator and the interpolation from the next coarser one.
#[derive(Debug, Clone)]
struct Level {
    a: Sparse,
    /// The smoother's view of `a`.
    smoother: Smoother,
    /// Interpolation `P` (this level's unknowns × the coarser level's).
    p: Sparse,
    /// Restriction `R = Pᵀ`.
    r: Sparse,
}

/// What a hierarchy is made of, for logs and tests.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AmgInfo {
    /// Unknowns per level, finest first (the last is the dense coarse level).
    pub unknowns: Vec<usize>,
    /// Stored entries per level.
    pub nonzeros: Vec<usize>,
}

impl AmgInfo {
    /// Operator complexity: all levels' entries over the finest level's.
    pub fn operator_complexity(&self) -> f64 {
        self.nonzeros.iter().sum::<usize>() as f64 / self.nonzeros[0].max(1) as f64
    }
}

/// A Ruge–Stüben hierarchy of one matrix (see the module documentation).
#[derive(Debug, Clone)]
pub struct Amg {
    levels: Vec<Level>,
    /// The coarsest operator and its dense LU (`None` when it is singular: the cycle then
    /// smooths that level instead).
    coarse: Sparse,
    coarse_lu: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    coarse_smoother: Smoother,
    params: AmgParams,
}

impl Amg {
    /// Builds the hierarchy of `a`.
    pub fn new(a: &Csr, params: AmgParams) -> Self {
        let mut levels = Vec::new();
        let mut op = Sparse::from_csr(a);
        while op.rows > params.max_coarse && levels.len() + 1 < params.max_levels {
            let strong = strong_dependencies(&op, params.strength);
            let coarse = coarse_points(&strong);
            let n_coarse = coarse.iter().filter(|&&c| c).count();
            if n_coarse == 0 || 10 * n_coarse > 9 * op.rows {
                break;
            }
            let p = direct_interpolation(&op, &strong, &coarse);
            let r = p.transpose();
            let next = r.matmul(&op.matmul(&p, false), true);
            levels.push(Level {
                smoother: Smoother::new(&op),
                a: std::mem::replace(&mut op, next),
                p,
                r,
            });
        }
        let n = op.rows;
        let coarse_lu =
            (n > 0).then(|| nalgebra::DMatrix::from_row_slice(n, n, &op.to_dense()).lu());
        let coarse_lu = coarse_lu.filter(|lu| lu.is_invertible());
        Amg {
            levels,
            coarse_smoother: Smoother::new(&op),
            coarse: op,
            coarse_lu,
            params,
        }
    }

    /// The levels' sizes.
    pub fn info(&self) -> AmgInfo {
        let ops = self.levels.iter().map(|l| &l.a).chain([&self.coarse]);
        AmgInfo {
            unknowns: ops.clone().map(|a| a.rows).collect(),
            nonzeros: ops.map(|a| a.nonzeros()).collect(),
        }
    }

    /// `z = M⁻¹ r`: one V-cycle from `z = 0`.
    pub fn apply(&self, r: &[f64], z: &mut [f64]) {
        self.cycle(0, r, z);
    }

    fn cycle(&self, k: usize, b: &[f64], x: &mut [f64]) {
        x.fill(0.0);
        let Some(level) = self.levels.get(k) else {
            match &self.coarse_lu {
                Some(lu) => {
                    let sol = lu
                        .solve(&nalgebra::DVector::from_column_slice(b))
                        .expect("an invertible LU solves");
                    x.copy_from_slice(sol.as_slice());
                }
                None => {
                    for _ in 0..20 {
                        self.coarse_smoother.sweep(b, x, false);
                    }
                }
            }
            return;
        };
        for _ in 0..self.params.pre_sweeps {
            level.smoother.sweep(b, x, false);
        }
        let n = level.a.rows;
        let mut res = vec![0.0; n];
        level.a.mul(x, &mut res);
        res.par_chunks_mut(CHUNK)
            .zip(b.par_chunks(CHUNK))
            .for_each(|(res, b)| {
                for (r, b) in res.iter_mut().zip(b) {
                    *r = b - *r;
                }
            });
        let n_c = level.p.cols;
        let mut b_c = vec![0.0; n_c];
        level.r.mul(&res, &mut b_c);
        let mut x_c = vec![0.0; n_c];
        self.cycle(k + 1, &b_c, &mut x_c);
        // x += P x_c (res reused for P x_c).
        level.p.mul(&x_c, &mut res);
        x.par_chunks_mut(CHUNK)
            .zip(res.par_chunks(CHUNK))
            .for_each(|(x, e)| {
                for (x, e) in x.iter_mut().zip(e) {
                    *x += e;
                }
            });
        for _ in 0..self.params.post_sweeps {
            level.smoother.sweep(b, x, true);
        }
    }
}

/// `1/a_ii`, 0 where `a_ii = 0`.
fn inverse_diagonal(a: &Sparse) -> Vec<f64> {
    a.diagonal()
        .iter()
        .map(|&d| if d != 0.0 { 1.0 / d } else { 0.0 })
        .collect()
}

/// Hybrid Gauss–Seidel on one level: each row's off-diagonal entries split into those inside
/// its chunk of [`CHUNK`] rows (`local`, columns counted from the chunk's first row) and the
/// rest (`remote`), so that a sweep reads the chunk's newest values and the others' values
/// before the sweep without a test per entry.
#[derive(Debug, Clone)]
struct Smoother {
    local: Sparse,
    remote: Sparse,
    /// `1/a_ii` (0 where `a_ii = 0`: the sweep leaves that unknown alone).
    inv_diag: Vec<f64>,
}

impl Smoother {
    fn new(a: &Sparse) -> Self {
        type Rows = (Vec<usize>, Vec<u32>, Vec<f64>);
        let split: Vec<(Rows, Rows)> = (0..a.rows.div_ceil(CHUNK))
            .into_par_iter()
            .map(|k| {
                let r0 = k * CHUNK;
                let r1 = (r0 + CHUNK).min(a.rows);
                let entries = a.row_ptr[r1] - a.row_ptr[r0];
                let mut local: Rows = (
                    Vec::with_capacity(r1 - r0),
                    Vec::with_capacity(entries),
                    Vec::with_capacity(entries),
                );
                let mut remote: Rows = local.clone();
                for r in r0..r1 {
                    let (c, v) = a.row(r);
                    for (&c, &v) in c.iter().zip(v) {
                        let cu = c as usize;
                        if cu == r {
                            continue;
                        }
                        if (r0..r1).contains(&cu) {
                            local.1.push((cu - r0) as u32);
                            local.2.push(v);
                        } else {
                            remote.1.push(c);
                            remote.2.push(v);
                        }
                    }
                    local.0.push(local.1.len());
                    remote.0.push(remote.1.len());
                }
                (local, remote)
            })
            .collect();
        let (mut local, mut remote) = (Sparse::default(), Sparse::default());
        for m in [&mut local, &mut remote] {
            m.rows = a.rows;
            m.cols = a.cols;
            m.row_ptr.push(0);
        }
        for (l, r) in split {
            for (m, (ends, col, val)) in [(&mut local, l), (&mut remote, r)] {
                let base = m.col.len();
                m.row_ptr.extend(ends.iter().map(|e| base + e));
                m.col.extend(col);
                m.val.extend(val);
            }
        }
        Smoother {
            local,
            remote,
            inv_diag: inverse_diagonal(a),
        }
    }

    /// One sweep on `A x = b` (forward, or `backward`): within each chunk, rows in order with the
    /// chunk's newest values; outside it the values before the sweep.
    ///
    /// $$ x_i \leftarrow \frac{1}{a_{ii}}\Big(b_i - \sum_{j \ne i} a_{ij} x_j\Big). $$
    fn sweep(&self, b: &[f64], x: &mut [f64], backward: bool) {
        let old = x.to_vec();
        x.par_chunks_mut(CHUNK).enumerate().for_each(|(k, xc)| {
            let r0 = k * CHUNK;
            // b − (remote part) first, for the whole chunk, from the values before the sweep.
            let mut rhs: Vec<f64> = (0..xc.len())
                .map(|i| {
                    let (c, v) = self.remote.row(r0 + i);
                    b[r0 + i]
                        - v.iter()
                            .zip(c)
                            .map(|(v, &c)| v * old[c as usize])
                            .sum::<f64>()
                })
                .collect();
            let mut update = |i: usize| {
                let r = r0 + i;
                if self.inv_diag[r] == 0.0 {
                    return;
                }
                let (c, v) = self.local.row(r);
                let s: f64 = v.iter().zip(c).map(|(v, &c)| v * xc[c as usize]).sum();
                xc[i] = (rhs[i] - s) * self.inv_diag[r];
            };
            if backward {
                (0..rhs.len()).rev().for_each(&mut update);
            } else {
                (0..rhs.len()).for_each(&mut update);
            }
            rhs.clear();
        });
    }
}

/// The strength graph: row i lists the columns j ≠ i it depends on strongly,
/// `|a_ij| ≥ θ max_{k≠i} |a_ik|` (none when the row has no off-diagonal entry), in column order.
fn strong_dependencies(a: &Sparse, theta: f64) -> Sparse {
    let rows: Vec<Vec<u32>> = (0..a.rows)
        .into_par_iter()
        .map(|r| {
            let (c, v) = a.row(r);
            let off = c.iter().zip(v).filter(|(&c, _)| c as usize != r);
            let max = off.clone().map(|(_, v)| v.abs()).fold(0.0, f64::max);
            if max == 0.0 {
                return Vec::new();
            }
            off.filter(|(_, v)| v.abs() >= theta * max)
                .map(|(&c, _)| c)
                .collect()
        })
        .collect();
    let mut row_ptr = Vec::with_capacity(a.rows + 1);
    row_ptr.push(0);
    let mut col = Vec::new();
    for r in rows {
        col.extend(r);
        row_ptr.push(col.len());
    }
    Sparse {
        rows: a.rows,
        cols: a.cols,
        val: vec![1.0; col.len()],
        row_ptr,
        col,
    }
}

/// The Ruge–Stüben first pass (see the module documentation): `true` for a coarse point.
/// The undecided points wait in buckets by measure (a point's measure counts the undecided
/// points that depend on it once and the fine ones twice), so that each change is O(1); the
/// newest point of the fullest bucket is taken first.
fn coarse_points(strong: &Sparse) -> Vec<bool> {
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        Undecided,
        Coarse,
        Fine,
    }
    const NONE: u32 = u32::MAX;
    let n = strong.rows;
    // influences: row j lists the points that depend strongly on j.
    let influences = strong.transpose();
    let mut lambda: Vec<usize> = (0..n)
        .map(|i| influences.row_ptr[i + 1] - influences.row_ptr[i])
        .collect();
    let mut state: Vec<State> = (0..n)
        .map(|i| {
            if strong.row(i).0.is_empty() && lambda[i] == 0 {
                State::Fine
            } else {
                State::Undecided
            }
        })
        .collect();
    let levels = 2 * lambda.iter().copied().max().unwrap_or(0) + 1;
    let mut head = vec![NONE; levels];
    let (mut next, mut prev) = (vec![NONE; n], vec![NONE; n]);
    let mut top = 0;
    let insert = |i: usize, l: usize, head: &mut [u32], next: &mut [u32], prev: &mut [u32]| {
        next[i] = head[l];
        prev[i] = NONE;
        if head[l] != NONE {
            prev[head[l] as usize] = i as u32;
        }
        head[l] = i as u32;
    };
    let remove = |i: usize, l: usize, head: &mut [u32], next: &mut [u32], prev: &mut [u32]| {
        if prev[i] != NONE {
            next[prev[i] as usize] = next[i];
        } else {
            head[l] = next[i];
        }
        if next[i] != NONE {
            prev[next[i] as usize] = prev[i];
        }
    };
    for i in 0..n {
        if state[i] == State::Undecided {
            insert(i, lambda[i], &mut head, &mut next, &mut prev);
            top = top.max(lambda[i]);
        }
    }
    loop {
        while head[top] == NONE && top > 0 {
            top -= 1;
        }
        if head[top] == NONE {
            break;
        }
        let i = head[top] as usize;
        remove(i, top, &mut head, &mut next, &mut prev);
        state[i] = State::Coarse;
        for &j in influences.row(i).0 {
            let j = j as usize;
            if state[j] != State::Undecided {
                continue;
            }
            remove(j, lambda[j], &mut head, &mut next, &mut prev);
            state[j] = State::Fine;
            for &k in strong.row(j).0 {
                let k = k as usize;
                if state[k] == State::Undecided {
                    remove(k, lambda[k], &mut head, &mut next, &mut prev);
                    lambda[k] += 1;
                    insert(k, lambda[k], &mut head, &mut next, &mut prev);
                    top = top.max(lambda[k]);
                }
            }
        }
        for &j in strong.row(i).0 {
            let j = j as usize;
            if state[j] == State::Undecided && lambda[j] > 0 {
                remove(j, lambda[j], &mut head, &mut next, &mut prev);
                lambda[j] -= 1;
                insert(j, lambda[j], &mut head, &mut next, &mut prev);
            }
        }
    }
    state.into_iter().map(|s| s == State::Coarse).collect()
}

/// Direct interpolation (see the module documentation): rows are `a`'s unknowns, columns the
/// coarse points in index order.
fn direct_interpolation(a: &Sparse, strong: &Sparse, coarse: &[bool]) -> Sparse {
    let mut index = vec![u32::MAX; a.rows];
    let mut n_c = 0u32;
    for (i, &c) in coarse.iter().enumerate() {
        if c {
            index[i] = n_c;
            n_c += 1;
        }
    }
    let rows: Vec<Vec<(u32, f64)>> = (0..a.rows)
        .into_par_iter()
        .map(|i| {
            if coarse[i] {
                return vec![(index[i], 1.0)];
            }
            let (c, v) = a.row(i);
            let diag = c
                .iter()
                .position(|&c| c as usize == i)
                .map_or(0.0, |q| v[q]);
            if diag == 0.0 {
                return Vec::new();
            }
            let sign = diag.signum();
            let strong_i = strong.row(i).0;
            let is_ci = |j: u32| coarse[j as usize] && strong_i.binary_search(&j).is_ok();
            let (mut neg, mut pos, mut neg_c, mut pos_c) = (0.0, 0.0, 0.0, 0.0);
            for (&j, &aij) in c.iter().zip(v) {
                if j as usize == i {
                    continue;
                }
                let a = sign * aij;
                let in_c = is_ci(j);
                if a < 0.0 {
                    neg += a;
                    if in_c {
                        neg_c += a;
                    }
                } else {
                    pos += a;
                    if in_c {
                        pos_c += a;
                    }
                }
            }
            let mut d = sign * diag;
            let alpha = if neg_c != 0.0 { neg / neg_c } else { 0.0 };
            let beta = if pos_c != 0.0 {
                pos / pos_c
            } else {
                d += pos;
                0.0
            };
            c.iter()
                .zip(v)
                .filter(|(&j, _)| j as usize != i && is_ci(j))
                .map(|(&j, &aij)| {
                    let a = sign * aij;
                    let w = if a < 0.0 {
                        -alpha * a / d
                    } else {
                        -beta * a / d
                    };
                    (index[j as usize], w)
                })
                .filter(|&(_, w)| w != 0.0)
                .collect()
        })
        .collect();
    let mut row_ptr = Vec::with_capacity(a.rows + 1);
    row_ptr.push(0);
    let (mut col, mut val) = (Vec::new(), Vec::new());
    for row in rows {
        for (j, w) in row {
            col.push(j);
            val.push(w);
        }
        row_ptr.push(col.len());
    }
    Sparse {
        rows: a.rows,
        cols: n_c as usize,
        row_ptr,
        col,
        val,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 5-point Laplacian (Dirichlet) on an `m × m` grid, with an upwind convection term `c`
    /// that makes it nonsymmetric (as the PPE is), and a right-hand side.
    fn poisson(m: usize, c: f64) -> (Csr, Vec<f64>) {
        let n = m * m;
        let (mut row_ptr, mut col, mut val) = (vec![0], Vec::new(), Vec::new());
        for i in 0..m {
            for j in 0..m {
                let r = i * m + j;
                let mut entries = vec![(r, 4.0 + c)];
                if i > 0 {
                    entries.push((r - m, -1.0 - c));
                }
                if i + 1 < m {
                    entries.push((r + m, -1.0));
                }
                if j > 0 {
                    entries.push((r - 1, -1.0));
                }
                if j + 1 < m {
                    entries.push((r + 1, -1.0));
                }
                entries.sort_by_key(|e| e.0);
                for (k, v) in entries {
                    col.push(k);
                    val.push(v);
                }
                row_ptr.push(col.len());
            }
        }
        let b = (0..n)
            .map(|k| ((k * 7919) % 97) as f64 / 97.0 - 0.3)
            .collect();
        (
            Csr {
                n,
                row_ptr,
                col,
                val,
            },
            b,
        )
    }

    fn dense(m: &Sparse) -> Vec<f64> {
        m.to_dense()
    }

    /// A small rectangular matrix with a repeated column in a row's products.
    fn sample(rows: usize, cols: usize, seed: usize) -> Sparse {
        let mut s = Sparse {
            rows,
            cols,
            row_ptr: vec![0],
            ..Default::default()
        };
        for r in 0..rows {
            let mut cs: Vec<u32> = (0..cols)
                .filter(|c| (r * 31 + c * 17 + seed) % 5 < 2)
                .map(|c| c as u32)
                .collect();
            cs.dedup();
            for c in cs {
                s.col.push(c);
                s.val
                    .push(((r * 13 + c as usize * 7 + seed) % 11) as f64 - 5.0);
            }
            s.row_ptr.push(s.col.len());
        }
        s
    }

    #[test]
    fn products_and_transposes_match_the_dense_ones() {
        let (a, b) = (sample(9, 7, 1), sample(7, 5, 2));
        assert!(
            a.nonzeros() > 10 && b.nonzeros() > 10,
            "not a vacuous product"
        );
        let (da, db) = (dense(&a), dense(&b));
        for sorted in [false, true] {
            let c = a.matmul(&b, sorted);
            let dc = dense(&c);
            for i in 0..9 {
                for j in 0..5 {
                    let want: f64 = (0..7).map(|k| da[i * 7 + k] * db[k * 5 + j]).sum();
                    assert_eq!(dc[i * 5 + j], want, "({i}, {j})");
                }
            }
            if sorted {
                for r in 0..c.rows {
                    assert!(c.row(r).0.windows(2).all(|w| w[0] < w[1]), "row {r} sorted");
                }
            }
        }
        let t = a.transpose();
        let dt = dense(&t);
        for i in 0..9 {
            for j in 0..7 {
                assert_eq!(dt[j * 9 + i], da[i * 7 + j]);
            }
        }
    }

    /// Every fine point with a strong dependency depends strongly on a coarse point (the first
    /// pass makes a point fine only next to a new coarse point), the split is neither all
    /// coarse nor all fine, and the interpolation copies the coarse points.
    #[test]
    fn the_splitting_gives_every_fine_point_a_coarse_neighbour() {
        let (a, _) = poisson(40, 0.5);
        let a = Sparse::from_csr(&a);
        let strong = strong_dependencies(&a, 0.25);
        let coarse = coarse_points(&strong);
        let n_c = coarse.iter().filter(|&&c| c).count();
        // The 5-point stencil coarsens red–black: half the points (Stüben 2001, §A.7).
        assert!(n_c > 0 && n_c <= a.rows / 2, "{n_c} coarse of {}", a.rows);
        for i in (0..a.rows).filter(|&i| !coarse[i]) {
            let s = strong.row(i).0;
            assert!(
                s.is_empty() || s.iter().any(|&j| coarse[j as usize]),
                "fine point {i} has no strong coarse neighbour"
            );
        }
        let p = direct_interpolation(&a, &strong, &coarse);
        assert_eq!((p.rows, p.cols), (a.rows, n_c));
        for i in (0..a.rows).filter(|&i| coarse[i]) {
            assert_eq!(p.row(i).1, &[1.0]);
        }
        // Direct interpolation reproduces constants on rows with a zero row sum: interior
        // Laplacian rows of the symmetric grid (c = 0).
        let (a0, _) = poisson(40, 0.0);
        let a0 = Sparse::from_csr(&a0);
        let s0 = strong_dependencies(&a0, 0.25);
        let c0 = coarse_points(&s0);
        let p0 = direct_interpolation(&a0, &s0, &c0);
        let mut ones = vec![0.0; p0.rows];
        p0.mul(&vec![1.0; p0.cols], &mut ones);
        for (i, one) in ones.iter().enumerate() {
            let (r, c) = (i / 40, i % 40);
            if (1..39).contains(&r) && (1..39).contains(&c) {
                assert!((one - 1.0).abs() < 1e-14, "row {i}: {one}");
            }
        }
    }

    /// On a 64 × 64 nonsymmetric grid operator, multigrid-preconditioned BiCGSTAB reaches 1e-10
    /// in at most 15 iterations (measured 7), a small fraction of Jacobi's (measured 124), and
    /// to the same solution.
    #[test]
    fn the_cycle_preconditions_a_grid_operator() {
        use crate::krylov::{bicgstab_amg, bicgstab_jacobi, KrylovParams};
        let (a, b) = poisson(64, 0.5);
        let amg = Amg::new(&a, AmgParams::default());
        let info = amg.info();
        assert!(info.unknowns.len() >= 3, "a hierarchy: {:?}", info.unknowns);
        assert!(*info.unknowns.last().unwrap() <= 100);
        assert!(info.operator_complexity() < 3.0, "{info:?}");
        let params = KrylovParams {
            rel_tolerance: 1e-10,
            abs_tolerance: 0.0,
            max_iterations: 2000,
        };
        let mut x = vec![0.0; a.n];
        let mg = bicgstab_amg(&a, &amg, &[&b], &mut [&mut x], params)
            .pop()
            .unwrap()
            .unwrap();
        let mut y = vec![0.0; a.n];
        let jac = bicgstab_jacobi(&a, &b, &mut y, params).unwrap();
        assert!(a.relative_residual(&x, &b) < 1e-10);
        assert!(
            (1..=15).contains(&mg.iterations) && 5 * mg.iterations < jac.iterations,
            "multigrid {} vs Jacobi {} iterations",
            mg.iterations,
            jac.iterations
        );
        let diff = x
            .iter()
            .zip(&y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        let scale = y.iter().map(|q| q.abs()).fold(0.0, f64::max);
        assert!(diff < 1e-7 * scale, "{diff:e} of {scale:e}");
    }

    /// A matrix no larger than `max_coarse` is its own coarsest level: one cycle is the dense
    /// LU solve. An empty matrix has an empty cycle.
    #[test]
    fn a_small_matrix_is_solved_exactly_by_one_cycle() {
        let (a, b) = poisson(8, 0.5);
        let amg = Amg::new(&a, AmgParams::default());
        assert_eq!(amg.info().unknowns, vec![64]);
        let mut z = vec![0.0; 64];
        amg.apply(&b, &mut z);
        assert!(a.relative_residual(&z, &b) < 1e-13);
        let empty = Amg::new(&Csr::default(), AmgParams::default());
        let mut none: Vec<f64> = Vec::new();
        empty.apply(&[], &mut none);
        assert_eq!(empty.info().unknowns, vec![0]);
    }

    /// One hybrid sweep on a single chunk is an exact Gauss–Seidel sweep, the rows in order.
    #[test]
    fn one_chunk_sweeps_are_gauss_seidel() {
        let (a, b) = poisson(10, 0.5);
        let s = Smoother::new(&Sparse::from_csr(&a));
        let d = a.to_dense();
        for backward in [false, true] {
            let mut x = vec![0.1; a.n];
            s.sweep(&b, &mut x, backward);
            let mut want = vec![0.1; a.n];
            let order: Vec<usize> = if backward {
                (0..a.n).rev().collect()
            } else {
                (0..a.n).collect()
            };
            for &i in &order {
                let off: f64 = (0..a.n)
                    .filter(|&j| j != i)
                    .map(|j| d[i * a.n + j] * want[j])
                    .sum();
                want[i] = (b[i] - off) / d[i * a.n + i];
            }
            for i in 0..a.n {
                assert!(
                    (x[i] - want[i]).abs() <= 1e-14 * want[i].abs().max(1.0),
                    "{i}"
                );
            }
        }
    }
}
