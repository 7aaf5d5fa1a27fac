//! The semi-implicit `DA/Dt` term: a Helmholtz system for the velocity increment.
//!
//! With `T = … + c DA/Dt + …` (c = Ψ1 for the Rivlin–Ericksen forms, −Ψ1/2 for CEF) and an
//! incompressible flow (`∇·A = ∇²v`), the term contributes `c ∂(∇²v)/∂t` to `ρ Dv/Dt`. Taken at
//! the new time level, `c ∇²(vⁿ⁺¹ − vⁿ)/Δt`, the velocity step becomes
//!
//! $$ \left(\rho_i - c\,\nabla^2\right) \Delta v = \rho_i\, \Delta v^{*}, $$
//!
//! `Δv*` the explicit increment (every other force, the convected part of the `c` term
//! included) and ∇² the Laplacian (3.37):
//!
//! $$ (\nabla^2 f)_i = 2 \sum_j V_j (f_i - f_j) F_{ij}, \qquad F_{ij} = \frac{1}{r_{ij}}\frac{dW}{dr}. $$
//!
//! Unknowns are the fluid particles; boundary and buffer particles keep their velocities
//! (`Δv_j = 0` in the sums). Row i:
//! `(ρ_i − 2c Σ_j V_j F_ij) Δv_i + 2c Σ_{j fluid} V_j F_ij Δv_j = ρ_i Δv*_i`, one matrix for
//! both components, solved for both at once ([`PressureSolver::solve_columns`]) by sparse LU
//! (the pressure solvers' [`SparseLu`]), BiCGSTAB, CG or, for tests, dense LU.
//!
//! ## The symmetric form (for CG)
//!
//! The matrix is `A = D + S diag(V)`, with `D` diagonal and `S_ij = 2c F_ij` symmetric
//! (`F_ij = F_ji`: the same kernel term of the same distance), so `B = A diag(V)⁻¹` is
//! symmetric. With `y_i = V_i Δv_i` the step reads
//!
//! $$ \frac{\rho_i - 2c\sum_j V_j F_{ij}}{V_i}\, y_i + 2c \sum_{j\ \rm fluid} F_{ij}\, y_j
//! = \rho_i \Delta v^*_i , $$
//!
//! the same right-hand side and the same residual (`B y = A Δv`). For `c > 0` (the implicit
//! viscous step; `F_ij ≤ 0`) `B` has a positive diagonal and negative off-diagonal entries
//! whose row sums stay below the diagonal by `ρ_i/V_i` (up to the spread of the volumes): it is
//! positive definite, and the conjugate-gradient method ([`crate::ppe::Cg`]) solves it with one
//! matrix–vector product an iteration instead of BiCGSTAB's two. A solver that asks for it
//! ([`PressureSolver::needs_symmetric`]) gets this form.
//!
//! Mode analysis (physics.md §3.8): for a mode of symbol K (∇² → −K) the step is
//! `(ρ + cK) Δa = ρ Δa*`. For c > 0 the matrix is positive for every mode: the scheme is stable
//! where the lagged one fails (`cK > ρ`). For c < 0 (thesis Ψ1 < 0, the swelling sign) it is the
//! ill-posed continuum problem itself: every mode with `|c|K > ρ` grows, and since the
//! Laplacian's largest symbol exceeds that of the gradient–divergence route the lagged Case 3
//! uses, the semi-implicit bound on |Ψ1| is *lower* (claim C20b).

use crate::kernel::Kernel;
use crate::operators::SphContext;
use crate::particles::Kind;
use crate::ppe::{Csr, PpeSystem, PressureSolver, SolveError, SparseLu};
use nalgebra::Vector2;
use rayon::prelude::*;

/// What one semi-implicit velocity solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HelmholtzInfo {
    /// Unknowns (fluid particles).
    pub unknowns: usize,
    /// Stored matrix entries.
    pub nonzeros: usize,
    /// Largest relative residual of the two component solves.
    pub residual: f64,
    /// Iterations of the two component solves together (2 for a direct solve).
    pub iterations: usize,
    /// Component solves in which the Krylov iteration (BiCGSTAB, CG) broke down and sparse LU
    /// solved instead.
    pub fallbacks: usize,
    /// Component solves whose warm start reached the iteration limit and were solved again from
    /// zero ([`crate::ppe::SolveInfo::restarted`]).
    pub restarts: usize,
}

/// The Helmholtz matrix over the fluid particles and the maps between particles and unknowns.
#[derive(Clone, Debug, Default)]
pub struct HelmholtzSystem {
    /// The matrix (rows and columns: unknowns).
    pub a: Csr,
    /// The unknown of each particle (`usize::MAX`: not an unknown).
    pub row_of: Vec<usize>,
    /// The particle of each unknown.
    pub particle_of: Vec<usize>,
}

/// Reused storage of the Helmholtz step, kept by the solver from step to step: the linear
/// system (its matrix assembled in place), the particle ↔ unknown maps, the assembly's
/// per-chunk rows and the solve's right-hand sides and iterates. Nothing in it carries over
/// from one step to the next but the allocations: at 10⁴–10⁵ unknowns a fresh matrix each step
/// spent about as long in the operating system's page faults as in its assembly (measured,
/// BENCHMARKS.md, "The Helmholtz step's storage reused").
#[derive(Debug, Default)]
pub struct HelmholtzWorkspace {
    /// The system `A Δv = ρ Δv*`: its matrix `a` (rows and columns: unknowns); the other fields
    /// keep their defaults.
    lin: PpeSystem,
    /// The unknown of each particle (`usize::MAX`: not an unknown).
    row_of: Vec<usize>,
    /// The particle of each unknown.
    particle_of: Vec<usize>,
    /// Rows of each chunk of [`crate::krylov::CHUNK`] unknowns, before they are concatenated.
    chunks: Vec<ChunkRows>,
    /// Right-hand sides and iterates of the two components.
    rhs: Vec<Vec<f64>>,
    x: Vec<Vec<f64>>,
    /// The matrix is the symmetric form `B = A diag(V)⁻¹` (module documentation), its unknowns
    /// `y_i = V_i Δv_i`.
    symmetric: bool,
    /// The volume `V_i` of each unknown (symmetric form).
    volume: Vec<f64>,
}

/// One chunk's rows and its scratch.
#[derive(Debug, Default)]
struct ChunkRows {
    col: Vec<usize>,
    val: Vec<f64>,
    len: Vec<usize>,
    row: Vec<(usize, f64)>,
    order: Vec<u64>,
}

impl HelmholtzWorkspace {
    /// The assembled matrix (after [`assemble_into`]).
    pub fn matrix(&self) -> &Csr {
        &self.lin.a
    }

    /// The particle of each unknown (after [`assemble_into`]).
    pub fn particle_of(&self) -> &[usize] {
        &self.particle_of
    }
}

/// Assembles `ρ_i − c ∇²` (see the module documentation) over the fluid particles of `ctx`.
/// A fresh system: [`assemble_into`] with a new workspace.
pub fn assemble<K: Kernel>(ctx: &SphContext<K>, kind: &[Kind], c: f64) -> HelmholtzSystem {
    let mut ws = HelmholtzWorkspace::default();
    assemble_into(ctx, kind, c, false, &mut ws);
    HelmholtzSystem {
        a: ws.lin.a,
        row_of: ws.row_of,
        particle_of: ws.particle_of,
    }
}

/// Assembles `ρ_i − c ∇²` into `ws`, reusing its storage. Row i, over the neighbours j of i in
/// list order: `w_ij = 2c V_j F_ij`, the diagonal `ρ_i − Σ_j w_ij`, the entry `w_ij` in column
/// `row_of[j]` when j is an unknown; the row's entries then sorted by column (equal columns in
/// the order they came), equal columns added. With `symmetric`, the symmetric form (module
/// documentation): the entry `2c F_ij` in place of `w_ij` and the diagonal over `V_i`.
pub fn assemble_into<K: Kernel>(
    ctx: &SphContext<K>,
    kind: &[Kind],
    c: f64,
    symmetric: bool,
    ws: &mut HelmholtzWorkspace,
) {
    let n = kind.len();
    let HelmholtzWorkspace {
        lin,
        row_of,
        particle_of,
        chunks,
        symmetric: form,
        volume,
        ..
    } = ws;
    *form = symmetric;
    row_of.clear();
    row_of.resize(n, usize::MAX);
    particle_of.clear();
    for i in 0..n {
        if kind[i] == Kind::Fluid {
            row_of[i] = particle_of.len();
            particle_of.push(i);
        }
    }
    volume.clear();
    if symmetric {
        volume.extend(particle_of.iter().map(|&i| ctx.volume(i)));
    }
    let row_of = &*row_of;
    let particle_of = &*particle_of;
    chunks.resize_with(
        particle_of.len().div_ceil(crate::krylov::CHUNK),
        ChunkRows::default,
    );
    // Rows are built in parallel over fixed chunks of unknowns and concatenated in order: each
    // row's entries are those of the serial loop, whatever the thread count.
    chunks
        .par_iter_mut()
        .zip(particle_of.par_chunks(crate::krylov::CHUNK))
        .for_each(|(out, chunk)| {
            let ChunkRows {
                col,
                val,
                len,
                row,
                order,
            } = out;
            col.clear();
            val.clear();
            len.clear();
            // At most one entry per neighbour and the diagonal.
            let capacity: usize = chunk.iter().map(|&i| ctx.neighbours.of(i).len() + 1).sum();
            col.reserve(capacity);
            val.reserve(capacity);
            for &i in chunk {
                row.clear();
                let mut diag = ctx.rho[i];
                ctx.for_pairs_f(i, |j, _x_ij, f_ij| {
                    let w = 2.0 * c * ctx.volume(j) * f_ij;
                    diag -= w;
                    if row_of[j] != usize::MAX {
                        row.push((row_of[j], if symmetric { 2.0 * c * f_ij } else { w }));
                    }
                });
                if symmetric {
                    diag /= ctx.volume(i);
                }
                row.push((row_of[i], diag));
                // The entries by column, equal columns in the order they came (a stable sort's
                // order): integer keys (column, position), sorted.
                assert!(
                    n < 1 << 32 && row.len() < 1 << 32,
                    "columns and rows fit 32 bits"
                );
                order.clear();
                order.extend(
                    row.iter()
                        .enumerate()
                        .map(|(k, &(c, _))| ((c as u64) << 32) | k as u64),
                );
                insertion_sort(order);
                // A neighbour listed twice (a periodic image) adds into one entry.
                let start = col.len();
                for &key in order.iter() {
                    let (c, v) = row[(key & 0xffff_ffff) as usize];
                    if col.len() > start && col[col.len() - 1] == c {
                        *val.last_mut().expect("an entry") += v;
                    } else {
                        col.push(c);
                        val.push(v);
                    }
                }
                len.push(col.len() - start);
            }
        });
    let chunks = &chunks[..particle_of.len().div_ceil(crate::krylov::CHUNK)];
    let nnz: usize = chunks.iter().map(|c| c.col.len()).sum();
    let a = &mut lin.a;
    a.n = particle_of.len();
    a.row_ptr.clear();
    a.row_ptr.reserve(particle_of.len() + 1);
    a.col.clear();
    a.col.reserve(nnz);
    a.val.clear();
    a.val.reserve(nnz);
    a.row_ptr.push(0);
    for rows in chunks {
        for &l in &rows.len {
            let last = *a.row_ptr.last().expect("row_ptr starts at 0");
            a.row_ptr.push(last + l);
        }
        a.col.extend_from_slice(&rows.col);
        a.val.extend_from_slice(&rows.val);
    }
}

/// Sorts `keys` ascending, by insertion while that is cheap: O(n + inversions) for the rows'
/// keys, which come nearly sorted where the storage is re-sorted by cell (the neighbour lists
/// run through the cells in index order; the diagonal, pushed last, moves to its place); past
/// 4n moves (a scrambled storage) by the standard library's sort instead. The keys are
/// distinct (each holds its position), so the result is that of any sort.
fn insertion_sort(keys: &mut [u64]) {
    let mut budget = 4 * keys.len();
    for k in 1..keys.len() {
        let key = keys[k];
        let mut m = k;
        while m > 0 && keys[m - 1] > key {
            keys[m] = keys[m - 1];
            m -= 1;
        }
        keys[m] = key;
        budget = match budget.checked_sub(k - m) {
            Some(b) => b,
            None => {
                keys.sort_unstable();
                return;
            }
        };
    }
}

/// Solves `sys.a Δv = ρ Δv*` for both components with `solver`; `dv` holds `Δv*` of every
/// particle on entry and `Δv` on exit (unchanged for particles that are not unknowns). `rho`
/// are the particle densities. [`solve_in`] on a workspace holding `sys`.
pub fn solve(
    sys: HelmholtzSystem,
    rho: &[f64],
    dv: &mut [Vector2<f64>],
    solver: &mut dyn PressureSolver,
) -> Result<HelmholtzInfo, SolveError> {
    let mut ws = HelmholtzWorkspace {
        lin: PpeSystem {
            a: sys.a,
            ..Default::default()
        },
        row_of: sys.row_of,
        particle_of: sys.particle_of,
        ..Default::default()
    };
    solve_in(&mut ws, rho, dv, solver)
}

/// Solves the system [`assemble_into`] left in `ws` for both components with `solver`; `dv`
/// holds `Δv*` of every particle on entry and `Δv` on exit (unchanged for particles that are
/// not unknowns). `rho` are the particle densities.
pub fn solve_in(
    ws: &mut HelmholtzWorkspace,
    rho: &[f64],
    dv: &mut [Vector2<f64>],
    solver: &mut dyn PressureSolver,
) -> Result<HelmholtzInfo, SolveError> {
    let m = ws.particle_of.len();
    let mut info = HelmholtzInfo {
        unknowns: m,
        nonzeros: ws.lin.a.val.len(),
        residual: 0.0,
        iterations: 0,
        fallbacks: 0,
        restarts: 0,
    };
    if m == 0 {
        return Ok(info);
    }
    let HelmholtzWorkspace {
        lin,
        particle_of,
        rhs,
        x,
        symmetric,
        volume,
        ..
    } = ws;
    assert!(
        !solver.needs_symmetric() || *symmetric,
        "{} needs the symmetric form: assemble_into(.., symmetric = true, ..)",
        solver.name()
    );
    // Both components at once (one factorisation, or one pass over the matrix per product of
    // both iterations), each with the bits of its own solve. The initial guess of an iterative
    // solver: Δv* itself (the matrix is ρ_i on its diagonal plus the viscous coupling, so Δv* is
    // close to the solution); a direct solver ignores it.
    rhs.resize_with(2, Vec::new);
    x.resize_with(2, Vec::new);
    for comp in 0..2 {
        rhs[comp].clear();
        rhs[comp].extend(particle_of.iter().map(|&i| rho[i] * dv[i][comp]));
        x[comp].clear();
        if *symmetric {
            x[comp].extend(
                particle_of
                    .iter()
                    .zip(volume.iter())
                    .map(|(&i, v)| v * dv[i][comp]),
            );
        } else {
            x[comp].extend(particle_of.iter().map(|&i| dv[i][comp]));
        }
    }
    for s in solver.solve_columns(lin, &rhs[..], &mut x[..])? {
        info.residual = info.residual.max(s.residual);
        info.iterations += s.iterations;
        info.fallbacks += s.fallback as usize;
        info.restarts += s.restarted as usize;
    }
    for (r, &i) in particle_of.iter().enumerate() {
        dv[i] = if *symmetric {
            Vector2::new(x[0][r] / volume[r], x[1][r] / volume[r])
        } else {
            Vector2::new(x[0][r], x[1][r])
        };
    }
    Ok(info)
}

/// The solver of the semi-implicit step: sparse LU (a fresh factorisation each step; the
/// pattern changes as the particles move).
pub fn default_solver() -> SparseLu {
    SparseLu::default()
}

/// Relative residual the iterative Helmholtz solve ([`iterative_solver`]) stops at: ten orders
/// of magnitude below the increment it solves for, so that its error stays far below every
/// velocity tolerance of the register (the smallest, C10's, is 1e-4 of v_max per profile).
pub const ITERATIVE_TOLERANCE: f64 = 1e-10;

/// The iterative alternative (`solver.helmholtz_method = "bicgstab"`): BiCGSTAB with a Jacobi
/// preconditioner ([`crate::krylov::bicgstab_jacobi`]), warm-started from the explicit increment Δv*, to
/// [`ITERATIVE_TOLERANCE`]. The matrix `ρ_i − c∇²` is dominated by its diagonal at the steps the
/// implicit viscous step takes (a few times the explicit bound), so a few iterations replace a
/// fresh factorisation (`summary.json`'s `helmholtz` block gives the iterations of a run).
pub fn iterative_solver() -> crate::ppe::Bicgstab {
    crate::ppe::Bicgstab {
        tolerance: ITERATIVE_TOLERANCE,
        max_iterations: ITERATIVE_MAX_ITERATIONS,
    }
}

/// The conjugate-gradient alternative (`solver.helmholtz_method = "cg"`): CG with a Jacobi
/// preconditioner ([`crate::krylov::cg_jacobi_columns`]) on the symmetric form (module
/// documentation), warm-started from the explicit increment, to [`ITERATIVE_TOLERANCE`] on the
/// same residual as [`iterative_solver`], one matrix–vector product an iteration instead of two.
/// The symmetric form is positive definite for a positive coefficient (the implicit viscous
/// step); for a negative one (the semi-implicit `DA/Dt` term with the thesis's Ψ1 < 0) CG
/// reports the breakdown and the step falls back to sparse LU.
pub fn cg_solver() -> crate::ppe::Cg {
    crate::ppe::Cg {
        tolerance: ITERATIVE_TOLERANCE,
        max_iterations: ITERATIVE_MAX_ITERATIONS,
    }
}

/// Iteration limit of one component solve of [`iterative_solver`] and [`cg_solver`]: a cap, not a setting. The
/// benchmark die at Re = 0.1 with the implicit viscous step at its CFL step takes about 7 per
/// component at ny = 10 (measured, `summary.json`); a solve that reaches the cap has not
/// converged and stops the run with `SolveError::NoConvergence` naming it, rather than
/// continuing with an unconverged velocity.
pub const ITERATIVE_MAX_ITERATIONS: usize = 1000;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::QuinticSpline;
    use crate::lattice::{rectangular, ParticleBlock, SplitMix64};
    use crate::neighbours::Domain;
    use crate::operators::laplacian_at;
    use crate::ppe::DenseLu;

    /// A 12 × 12 fluid block inside two rings of boundary particles, jittered.
    fn block() -> (ParticleBlock<QuinticSpline>, Vec<Kind>) {
        let dx = 1e-3;
        let mut x = rectangular(-8..=7, -8..=7, dx, dx, Vector2::new(0.5 * dx, 0.5 * dx));
        let mut rng = SplitMix64::new(3);
        for p in &mut x {
            *p += Vector2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * (0.2 * dx);
        }
        let kind = x
            .iter()
            .map(|p| {
                if p.x.abs() < 6.0 * dx && p.y.abs() < 6.0 * dx {
                    Kind::Fluid
                } else {
                    Kind::Wall
                }
            })
            .collect();
        let b = ParticleBlock::new(QuinticSpline, 1.6 * dx, Domain::open(), x, dx * dx, 1000.0)
            .unwrap();
        (b, kind)
    }

    #[test]
    fn the_matrix_applies_rho_minus_c_times_the_laplacian() {
        // For a field that vanishes on the boundary particles, A f = ρ f − c ∇²f with ∇² the
        // operator of `laplacian_at`, at every fluid particle, to rounding.
        let (b, kind) = block();
        let ctx = b.ctx();
        let c = -3e-4;
        let sys = assemble(&ctx, &kind, c);
        let f: Vec<f64> =
            b.x.iter()
                .zip(&kind)
                .map(|(p, k)| {
                    if *k == Kind::Fluid {
                        (p.x * 900.0).sin() + p.y * 300.0
                    } else {
                        0.0
                    }
                })
                .collect();
        let x: Vec<f64> = sys.particle_of.iter().map(|&i| f[i]).collect();
        let mut y = vec![0.0; x.len()];
        sys.a.mul(&x, &mut y);
        let mut worst: f64 = 0.0;
        for (r, &i) in sys.particle_of.iter().enumerate() {
            let expect = ctx.rho[i] * f[i] - c * laplacian_at(&ctx, i, &f);
            worst = worst.max((y[r] - expect).abs() / expect.abs().max(1.0));
        }
        assert!(worst < 1e-12, "{worst:e}");
        assert_eq!(sys.a.n, kind.iter().filter(|k| **k == Kind::Fluid).count());
    }

    #[test]
    fn sparse_lu_matches_the_dense_reference() {
        let (b, kind) = block();
        let ctx = b.ctx();
        for c in [-2e-4, 5e-4] {
            let sys = assemble(&ctx, &kind, c);
            let rho = vec![1000.0; kind.len()];
            let dv0: Vec<Vector2<f64>> =
                b.x.iter()
                    .map(|p| Vector2::new((p.y * 700.0).cos(), p.x * 50.0))
                    .collect();
            let (mut sparse, mut dense) = (dv0.clone(), dv0.clone());
            let i_s = solve(sys.clone(), &rho, &mut sparse, &mut default_solver()).unwrap();
            let i_d = solve(sys, &rho, &mut dense, &mut DenseLu).unwrap();
            assert!(
                i_s.residual < 1e-12 && i_d.residual < 1e-12,
                "{i_s:?} {i_d:?}"
            );
            let scale = dense.iter().map(|v| v.norm()).fold(0.0, f64::max);
            let diff = sparse
                .iter()
                .zip(&dense)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            assert!(diff <= 1e-12 * scale, "c = {c}: {diff:e} of {scale:e}");
            // Boundary particles keep their increments.
            for (i, k) in kind.iter().enumerate() {
                if *k != Kind::Fluid {
                    assert_eq!(sparse[i], dv0[i]);
                }
            }
        }
    }

    #[test]
    fn without_a_rate_term_the_step_is_the_explicit_one() {
        let (b, kind) = block();
        let sys = assemble(&b.ctx(), &kind, 0.0);
        let rho = vec![1000.0; kind.len()];
        let dv0: Vec<Vector2<f64>> = b.x.iter().map(|p| Vector2::new(p.x, -p.y)).collect();
        let mut dv = dv0.clone();
        solve(sys, &rho, &mut dv, &mut default_solver()).unwrap();
        for (a, b) in dv.iter().zip(&dv0) {
            assert!((a - b).norm() <= 1e-15 * b.norm().max(1e-3));
        }
    }

    /// Densities within ±1 %: the volumes differ from particle to particle.
    fn vary_densities(b: &mut ParticleBlock<QuinticSpline>) {
        for (k, rho) in b.rho.iter_mut().enumerate() {
            *rho *= 1.0 + 0.01 * ((k * 37 % 11) as f64 / 5.0 - 1.0);
        }
    }

    /// The symmetric form is symmetric to the bit, has the plain form's pattern, and is the plain
    /// form with its columns divided by the volumes (to rounding): `B_ij V_j = A_ij`.
    #[test]
    fn the_symmetric_form_is_symmetric_and_the_plain_one_rescaled() {
        let (mut b, kind) = block();
        vary_densities(&mut b);
        let ctx = b.ctx();
        let c = 100.0 * 1e-5;
        let plain = assemble(&ctx, &kind, c);
        let mut ws = HelmholtzWorkspace::default();
        assemble_into(&ctx, &kind, c, true, &mut ws);
        let sym = ws.matrix();
        assert!(plain.a.same_pattern(sym) && sym.n > 50, "n = {}", sym.n);
        let dense = sym.to_dense();
        let n = sym.n;
        let mut off_diagonal = 0;
        for r in 0..n {
            for col in 0..n {
                let (x, y) = (dense[r * n + col], dense[col * n + r]);
                assert_eq!(x.to_bits(), y.to_bits(), "({r}, {col})");
                off_diagonal += (r != col && x != 0.0) as usize;
            }
        }
        assert!(
            off_diagonal > 10 * n,
            "a coupled matrix: {off_diagonal} entries"
        );
        let vol: Vec<f64> = ws.particle_of().iter().map(|&i| ctx.volume(i)).collect();
        for r in 0..n {
            for k in sym.row_ptr[r]..sym.row_ptr[r + 1] {
                let col = sym.col[k];
                let back = sym.val[k] * vol[col];
                let a = plain.a.val[k];
                assert!(
                    (back - a).abs() <= 1e-14 * a.abs(),
                    "({r}, {col}): {back:e} against {a:e}"
                );
            }
        }
    }

    /// CG on the symmetric form gives sparse LU's solution of the plain form to its tolerance,
    /// without a fallback, and the boundary particles keep their increments.
    #[test]
    fn cg_on_the_symmetric_form_solves_what_lu_does() {
        let (mut b, kind) = block();
        vary_densities(&mut b);
        let ctx = b.ctx();
        let rho = b.rho.clone();
        let dv0: Vec<Vector2<f64>> =
            b.x.iter()
                .map(|p| Vector2::new((p.y * 700.0).cos(), p.x * 50.0))
                .collect();
        for c in [2e-4, 1e-2] {
            let mut lu = dv0.clone();
            solve(
                assemble(&ctx, &kind, c),
                &rho,
                &mut lu,
                &mut default_solver(),
            )
            .unwrap();
            let mut ws = HelmholtzWorkspace::default();
            assemble_into(&ctx, &kind, c, true, &mut ws);
            let mut by_cg = dv0.clone();
            let mut cg = crate::ppe::Cg {
                tolerance: 1e-12,
                max_iterations: 1000,
            };
            let info = solve_in(&mut ws, &rho, &mut by_cg, &mut cg).unwrap();
            assert!(
                info.fallbacks == 0 && info.iterations > 4,
                "c = {c}: {info:?}"
            );
            let scale = lu.iter().map(|v| v.norm()).fold(0.0, f64::max);
            let diff = by_cg
                .iter()
                .zip(&lu)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            assert!(diff <= 1e-10 * scale, "c = {c}: {diff:e} of {scale:e}");
            let moved = by_cg.iter().zip(&dv0).filter(|(a, b)| a != b).count();
            assert!(moved > 50, "the solve changed the fluid's increments");
            for (i, k) in kind.iter().enumerate() {
                if *k != Kind::Fluid {
                    assert_eq!(by_cg[i], dv0[i]);
                }
            }
        }
    }

    /// A solver that needs the symmetric form refuses the plain one.
    #[test]
    #[should_panic(expected = "needs the symmetric form")]
    fn cg_refuses_the_plain_form() {
        let (b, kind) = block();
        let rho = vec![1000.0; kind.len()];
        let mut dv = vec![Vector2::new(1.0, 0.0); kind.len()];
        let mut cg = crate::ppe::Cg {
            tolerance: 1e-10,
            max_iterations: 100,
        };
        let _ = solve(assemble(&b.ctx(), &kind, 1e-3), &rho, &mut dv, &mut cg);
    }

    /// The insertion sort sorts as the standard library's sort does: random, nearly sorted,
    /// reversed and short inputs.
    #[test]
    fn insertion_sort_sorts() {
        let mut rng = SplitMix64::new(11);
        for len in [0, 1, 2, 7, 72, 300] {
            let random: Vec<u64> = (0..len).map(|_| (rng.next_f64() * 1e6) as u64).collect();
            let mut nearly: Vec<u64> = (0..len as u64).map(|k| k * 3).collect();
            if len > 3 {
                nearly.swap(1, len - 1);
                nearly.swap(0, 2);
            }
            let reversed: Vec<u64> = (0..len as u64).rev().collect();
            for keys in [random, nearly, reversed] {
                let mut a = keys.clone();
                let mut b = keys.clone();
                insertion_sort(&mut a);
                b.sort_unstable();
                assert_eq!(a, b, "len {len}");
            }
        }
    }
}
