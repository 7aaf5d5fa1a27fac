//! The pressure Poisson equation (PPE) of the projection step (ISPH, thesis §3.5, physics.md
//! §5.2) and the linear solvers behind the [`PressureSolver`] seam.
//!
//! The operator knows particles and neighbours, nothing of files or of the time loop:
//! [`assemble`] builds the CSR matrix straight from the neighbour lists, a [`PressureSolver`]
//! solves it and returns a [`SolveInfo`].
//!
//! ## The equation, row by row
//!
//! Every particle `i` is one of four roles ([`Role`]):
//!
//! * **interior** (a fluid particle not on the free surface): the SPH Laplacian (3.37) with
//!   constant density,
//!
//!   $$ -\frac{2}{\rho_0} \sum_j V_j\, (p_i - p_j)\, F_{ij} = -\frac{(\nabla\cdot v^*)_i}{\Delta t},
//!   \qquad F_{ij} = \frac{1}{r_{ij}} \frac{\partial W}{\partial r}\Big|_{r_{ij}} \le 0, $$
//!
//!   negated so that the diagonal is positive;
//! * **Dirichlet** (a free-surface particle): `p_i = 0` (thesis: "zero pressure" at the surface,
//!   physics.md §5.2, U), or the normal viscous stress `p_i = μ n·(L + Lᵀ)·n` with the full-stress
//!   viscous term ([`PpeInput::surface_pressure`]). It is not an unknown; its known value moves
//!   to its neighbours' right-hand sides. The die's
//!   inflow-buffer particles are Dirichlet too: the die is driven by its body force between two
//!   open ends at ambient pressure, the inlet and the extrudate. Measured alternatives, at
//!   Ψ1 = −4e-3 and with the earlier wall condition (below): the buffer with the walls' Neumann
//!   term (n = +x) ran away within 12 steps (the start-up's body force entered the inlet
//!   condition); a zero-gradient buffer left a pressure of 1.5e7 Pa in the die by 3 ms; a buffer
//!   at p = T_yy (the developed flow's normal-stress balance) changed nothing. (verification/
//!   STUDIES.md; the register's C22.)
//! * **wall** (wall or dummy particle with at least one fluid particle in reach):
//!   the pressure of the fluid near it continued through the wall with the normal gradient of
//!   the projection's Neumann condition `∂p/∂n = ρ (v* − v_b)·n/Δt` for a boundary at rest
//!   (Cummins & Rudman 1999; physics.md §5.2), in the form of Adami et al. (2012) restricted to
//!   the normal direction,
//!
//!   $$ p_b - \frac{\sum_f W_{bf}\, p_f}{\sum_f W_{bf}}
//!   = \frac{\sum_f W_{bf}\, \rho_0\, \frac{v^*_f\cdot n_b}{\Delta t}\,(n_b\cdot (x_b - x_f))}{\sum_f W_{bf}} $$
//!
//!   over the fluid neighbours `f` (surface particles included, with `p_f = 0`), where `v*` is
//!   the predicted velocity and `n_b` the boundary's unit normal into the fluid. The interior
//!   rows' `∇·v*` is then the fluid's own, over moving neighbours only: the flux through the
//!   wall enters once, here. The correction so removes the predicted wall-normal velocity,
//!   however it arose (a normal force in this step or a normal velocity left from earlier ones).
//!   Measured alternatives: without the right-hand side (a zero normal gradient, WSPH's
//!   `wall_pressure = "fluid"` rule) second-order fluid near the channel walls was pushed
//!   through them within 2.4 ms; with the acceleration `f* = (v* − vⁿ)/Δt` in place of `v*/Δt`
//!   and the wall's flux in `∇·v*` as well, a fluid at rest under gravity kept a velocity of
//!   0.96 g Δt away from the walls (the rows of a second-order channel crept off the walls);
//! * **outside** (a boundary particle with no fluid in reach): `p = 0`, not an unknown, and in no
//!   fluid particle's support.
//!
//! ## Units and tolerances
//!
//! Wall rows are multiplied by the mean interior diagonal, so that every row is in the units of
//! the interior ones, 1/s² (`(∇·v)/Δt`). A residual `r` then leaves a divergence error `r Δt` and
//! a relative volume change `r Δt²` per step; [`PpeSystem::abs_tolerance`] is the residual 2-norm
//! `ε_V √n / Δt²` of an RMS volume change `ε_V` (`solver.ppe.volume_tolerance`), below which an
//! iterative solver may stop whatever its relative residual: on a flow that is already
//! divergence-free the right-hand side is rounding noise, and resolving it to a relative
//! tolerance wastes iterations (measured: 72 BiCGSTAB iterations per step for transient
//! Poiseuille flow, 0 with the floor).
//!
//! ## Closed domains
//!
//! Without a Dirichlet particle (a closed periodic channel) the pressure is defined only up to a
//! constant and the matrix is singular (every row sums to zero). One row is then replaced by
//! `p = 0` ([`PpeInfo::pinned`]): the wall row with the largest kernel weight from the fluid (a
//! first-row wall particle, the best coupled; lowest index on ties), or the first interior row if
//! there is no wall. The pressure is then fixed to within the
//! constant that the projection's gradient ignores, and the one equation given up is a boundary
//! condition where it matters least, not a fluid particle's divergence: measured, pinning the
//! first fluid particle instead left its divergence uncorrected step after step, and the fluid
//! clumped around it until a second-order channel failed at 6.4 ms.

use crate::kernel::Kernel;
use crate::operators::SphContext;
use crate::particles::Kind;
use nalgebra::Vector2;
use rayon::prelude::*;

/// What a particle is in the PPE (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A fluid particle off the free surface: the SPH Laplacian row.
    Interior,
    /// A free-surface particle: `p = 0`, not an unknown.
    Dirichlet,
    /// A boundary or buffer particle with fluid in reach: the Shepard row.
    Wall,
    /// A boundary particle with no fluid in reach: `p = 0`, not an unknown.
    Outside,
}

/// A square sparse matrix in compressed sparse row form, columns sorted within each row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Csr {
    /// Number of rows (= columns).
    pub n: usize,
    /// Row `r` holds entries `row_ptr[r]..row_ptr[r + 1]`.
    pub row_ptr: Vec<usize>,
    /// Column of each entry.
    pub col: Vec<usize>,
    /// Value of each entry.
    pub val: Vec<f64>,
}

impl Csr {
    /// `y = A x`.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.par_iter_mut().enumerate().for_each(|(r, y_r)| {
            *y_r = (self.row_ptr[r]..self.row_ptr[r + 1])
                .map(|k| self.val[k] * x[self.col[k]])
                .sum();
        });
    }

    /// The diagonal entries (0 where a row has none).
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n)
            .map(|r| {
                (self.row_ptr[r]..self.row_ptr[r + 1])
                    .find(|&k| self.col[k] == r)
                    .map_or(0.0, |k| self.val[k])
            })
            .collect()
    }

    /// `‖A x − b‖₂ / ‖b‖₂` (`‖A x − b‖₂` when `b = 0`).
    pub fn relative_residual(&self, x: &[f64], b: &[f64]) -> f64 {
        let mut ax = vec![0.0; self.n];
        self.mul(x, &mut ax);
        let r: f64 = ax.iter().zip(b).map(|(a, b)| (a - b) * (a - b)).sum();
        let nb: f64 = b.iter().map(|b| b * b).sum();
        if nb > 0.0 {
            (r / nb).sqrt()
        } else {
            r.sqrt()
        }
    }

    /// Whether `other` has the same sparsity pattern.
    pub fn same_pattern(&self, other: &Csr) -> bool {
        self.n == other.n && self.row_ptr == other.row_ptr && self.col == other.col
    }

    /// Row-major dense copy (for the reference solver and tests).
    pub fn to_dense(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.n * self.n];
        for r in 0..self.n {
            for k in self.row_ptr[r]..self.row_ptr[r + 1] {
                d[r * self.n + self.col[k]] += self.val[k];
            }
        }
        d
    }
}

/// The assembled PPE: matrix, right-hand side and the particle ↔ unknown maps.
#[derive(Clone, Debug, Default)]
pub struct PpeSystem {
    /// The matrix.
    pub a: Csr,
    /// The right-hand side.
    pub rhs: Vec<f64>,
    /// The unknown of each particle (`usize::MAX`: none, `p = 0`).
    pub row_of: Vec<usize>,
    /// The particle of each unknown.
    pub particle_of: Vec<usize>,
    /// Facts about the assembly.
    pub info: PpeInfo,
    /// Absolute residual 2-norm below which an iterative solver may stop \[1/s²\] (see the
    /// module documentation).
    pub abs_tolerance: f64,
}

/// Facts about one assembly.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PpeInfo {
    /// Unknowns.
    pub unknowns: usize,
    /// Stored entries.
    pub nonzeros: usize,
    /// Interior (Laplacian) rows.
    pub interior: usize,
    /// Free-surface (Dirichlet) particles.
    pub dirichlet: usize,
    /// Wall (Shepard) rows.
    pub wall: usize,
    /// The particle whose row was replaced by `p = 0` because the system had no Dirichlet
    /// particle (a closed domain), if any (see the module documentation).
    pub pinned: Option<usize>,
}

/// The role of particle `i` (see the module documentation).
pub fn role<K: Kernel>(ctx: &SphContext<K>, kind: &[Kind], surface: &[bool], i: usize) -> Role {
    match kind[i] {
        Kind::Fluid if surface[i] => Role::Dirichlet,
        Kind::Fluid => Role::Interior,
        Kind::Inflow => Role::Dirichlet,
        _ => {
            let mut reach = false;
            ctx.for_pairs(i, |j, _, _| reach |= kind[j] == Kind::Fluid);
            if reach {
                Role::Wall
            } else {
                Role::Outside
            }
        }
    }
}

/// The fields the PPE is assembled from (all per particle).
#[derive(Clone, Copy, Debug)]
pub struct PpeInput<'a> {
    /// Particle kinds.
    pub kind: &'a [Kind],
    /// Free-surface flags (fluid particles with p = 0).
    pub surface: &'a [bool],
    /// `(∇·v*)_i` \[1/s\] (used on interior rows).
    pub div: &'a [f64],
    /// `v*_i`, the predicted velocity \[m/s\] (used on wall rows: `∂p/∂n = ρ0 v*·n/Δt`).
    pub v_star: &'a [Vector2<f64>],
    /// Unit normal into the fluid of each boundary or buffer particle (used on wall rows).
    pub normal: &'a [Vector2<f64>],
    /// Time step \[s\].
    pub dt: f64,
    /// Density \[kg/m³\].
    pub rho0: f64,
    /// RMS relative volume change per step that an iterative solve may leave \[–\].
    pub volume_tolerance: f64,
    /// The pressure of each free-surface (Dirichlet) fluid particle \[Pa\]; `None`: 0 (the
    /// thesis). The inflow buffer stays at 0.
    pub surface_pressure: Option<&'a [f64]>,
    /// Which fluid neighbours carry a wall row's Neumann flux `ρ0 v*·n/Δt`: `None`, every fluid
    /// particle in the wall particle's support (Cummins & Rudman); `Some(δ)`, only the fluid over
    /// the wall, `δ` the boundary particles' spacing \[m\] ([`wall_extent`]).
    pub wall_flux_spacing: Option<f64>,
}

/// The tangential extent `(t, s_lo, s_hi)` of the wall that boundary particle `b` belongs to, as
/// seen from `b`: with the unit normal `n_b` into the fluid and the tangent `t = (−n_y, n_x)`,
/// `s = t·(x_k − x_b)` over the boundary neighbours `k` in `b`'s own layer
/// (`|n_b·(x_k − x_b)| < δ/2`, `b` itself at `s = 0`), widened by `δ/2` (the wall ends half a
/// spacing past its last particle). A side that reaches to within `δ` of the support radius is
/// open (`±∞`): the wall goes on beyond what `b` sees. A fluid particle `f` is over the wall
/// where `s_lo ≤ t·(x_f − x_b) ≤ s_hi`. Past a wall's end, the die's exit lip, the fluid's own
/// wall-normal velocity (the extrudate swelling) is not a flux through the wall: counted there,
/// it enters the lip's rows with the weight 1/Δt, and the lip's pressure grows as the step
/// falls (measured on the benchmark die, verification/STUDIES.md).
pub fn wall_extent<K: Kernel>(
    ctx: &SphContext<K>,
    kind: &[Kind],
    n_b: Vector2<f64>,
    b: usize,
    spacing: f64,
) -> (Vector2<f64>, f64, f64) {
    let t = Vector2::new(-n_b.y, n_b.x);
    let reach = ctx.kernel.support() * ctx.h - spacing;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    ctx.for_pairs(b, |k, x_bk, _| {
        if matches!(kind[k], Kind::Wall | Kind::Dummy) && n_b.dot(&x_bk).abs() < 0.5 * spacing {
            let s = -t.dot(&x_bk);
            lo = lo.min(s);
            hi = hi.max(s);
        }
    });
    let lo = if lo <= -reach {
        f64::NEG_INFINITY
    } else {
        lo - 0.5 * spacing
    };
    let hi = if hi >= reach {
        f64::INFINITY
    } else {
        hi + 0.5 * spacing
    };
    (t, lo, hi)
}

/// One assembled row: its (column, value) entries, its right-hand side, and its Shepard weight
/// Σ_f W_bf (wall rows; 0 for interior rows).
type AssembledRow = (Vec<(usize, f64)>, f64, f64);

/// Assembles the PPE into `sys` (its allocations are reused).
///
/// Rows follow the particle order; each row's columns are sorted. Interior rows: the negated
/// SPH Laplacian (3.37) over `ρ0` against `−div_i/dt`; wall rows: the Shepard continuation of the
/// fluid pressure with the Neumann term; see the module documentation.
pub fn assemble<K: Kernel>(ctx: &SphContext<K>, input: &PpeInput, sys: &mut PpeSystem) {
    let PpeInput {
        kind,
        surface,
        div,
        v_star,
        normal,
        dt,
        rho0,
        volume_tolerance,
        surface_pressure,
        wall_flux_spacing,
    } = *input;
    // A Dirichlet neighbour's known pressure, where it is not 0.
    let known = |j: usize| match surface_pressure {
        Some(ps) if kind[j] == Kind::Fluid => ps[j],
        _ => 0.0,
    };
    let n_p = kind.len();
    let roles: Vec<Role> = (0..n_p)
        .into_par_iter()
        .map(|i| role(ctx, kind, surface, i))
        .collect();
    sys.row_of.clear();
    sys.row_of.resize(n_p, usize::MAX);
    sys.particle_of.clear();
    for (i, r) in roles.iter().enumerate() {
        if matches!(r, Role::Interior | Role::Wall) {
            sys.row_of[i] = sys.particle_of.len();
            sys.particle_of.push(i);
        }
    }
    let n = sys.particle_of.len();
    let row_of = &sys.row_of;
    // Each row's (column, value) list and right-hand side, in parallel; then concatenated.
    let rows: Vec<AssembledRow> = sys
        .particle_of
        .par_iter()
        .map(|&i| {
            let mut entries: Vec<(usize, f64)> = Vec::with_capacity(ctx.neighbours.of(i).len() + 1);
            let mut diag = 0.0;
            let mut weight = 0.0;
            let b = match roles[i] {
                Role::Interior => {
                    let mut known_sum = 0.0;
                    ctx.for_pairs_f(i, |j, _x_ij, f_ij| {
                        let c = -2.0 * ctx.volume(j) * f_ij / rho0;
                        diag += c;
                        if row_of[j] != usize::MAX {
                            entries.push((row_of[j], -c));
                        } else if surface_pressure.is_some() && roles[j] == Role::Dirichlet {
                            known_sum += c * known(j);
                        }
                    });
                    if surface_pressure.is_some() {
                        -div[i] / dt + known_sum
                    } else {
                        -div[i] / dt
                    }
                }
                _ => {
                    let (mut wsum, mut neumann) = (0.0, 0.0);
                    let n_b = normal[i];
                    let over = wall_flux_spacing.map(|d| wall_extent(ctx, kind, n_b, i, d));
                    ctx.for_pairs_fw(i, |j, x_ij, _f_ij, w| {
                        if kind[j] == Kind::Fluid {
                            wsum += w;
                            // x_ij = x_b − x_f
                            let flux = over.is_none_or(|(t, lo, hi)| {
                                let s = -t.dot(&x_ij);
                                lo <= s && s <= hi
                            });
                            if flux {
                                neumann += w * rho0 * (v_star[j].dot(&n_b) / dt) * n_b.dot(&x_ij);
                            }
                            if row_of[j] != usize::MAX {
                                entries.push((row_of[j], -w));
                            } else if surface_pressure.is_some() {
                                neumann += w * known(j);
                            }
                        }
                    });
                    for e in &mut entries {
                        e.1 /= wsum;
                    }
                    diag = 1.0;
                    weight = wsum;
                    neumann / wsum
                }
            };
            entries.push((row_of[i], diag));
            entries.sort_unstable_by_key(|e| e.0);
            // Periodic images can list the same neighbour once only, but merge defensively.
            entries.dedup_by(|later, kept| {
                if later.0 == kept.0 {
                    kept.1 += later.1;
                    true
                } else {
                    false
                }
            });
            (entries, b, weight)
        })
        .collect();
    let a = &mut sys.a;
    a.n = n;
    a.row_ptr.clear();
    a.col.clear();
    a.val.clear();
    a.row_ptr.push(0);
    sys.rhs.clear();
    // The pin candidate: the wall row of largest fluid weight (first on ties), else row 0.
    let (mut pin_row, mut pin_weight) = (0usize, 0.0);
    for (r, (entries, b, weight)) in rows.into_iter().enumerate() {
        if weight > pin_weight {
            (pin_row, pin_weight) = (r, weight);
        }
        for (c, v) in entries {
            a.col.push(c);
            a.val.push(v);
        }
        a.row_ptr.push(a.col.len());
        sys.rhs.push(b);
    }
    // Wall rows in the interior rows' units: scaled by the mean interior diagonal.
    let (mut dsum, mut dn) = (0.0, 0usize);
    for (r, &i) in sys.particle_of.iter().enumerate() {
        if roles[i] == Role::Interior {
            if let Some(k) = (a.row_ptr[r]..a.row_ptr[r + 1]).find(|&k| a.col[k] == r) {
                dsum += a.val[k];
                dn += 1;
            }
        }
    }
    let scale = if dn > 0 { dsum / dn as f64 } else { 1.0 };
    for (r, &i) in sys.particle_of.iter().enumerate() {
        if roles[i] == Role::Wall {
            for k in a.row_ptr[r]..a.row_ptr[r + 1] {
                a.val[k] *= scale;
            }
            sys.rhs[r] *= scale;
        }
    }
    sys.abs_tolerance = volume_tolerance * (n as f64).sqrt() / (dt * dt);
    let dirichlet = roles.iter().filter(|r| **r == Role::Dirichlet).count();
    let interior = roles.iter().filter(|r| **r == Role::Interior).count();
    let mut pinned = None;
    if dirichlet == 0 && n > 0 {
        let r = pin_row;
        for k in a.row_ptr[r]..a.row_ptr[r + 1] {
            a.val[k] = if a.col[k] == r { scale } else { 0.0 };
        }
        sys.rhs[r] = 0.0;
        pinned = Some(sys.particle_of[r]);
    }
    sys.info = PpeInfo {
        unknowns: n,
        nonzeros: a.col.len(),
        interior,
        dirichlet,
        wall: n - interior,
        pinned,
    };
}

/// What one solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveInfo {
    /// Iterations (1 for a direct solve).
    pub iterations: usize,
    /// Final relative residual `‖A p − b‖ / ‖b‖`, recomputed from the solution.
    pub residual: f64,
    /// A direct solver reused its symbolic factorisation.
    pub symbolic_reused: bool,
    /// The Krylov iteration (BiCGSTAB, CG) broke down (a non-finite residual; for CG also a
    /// non-positive curvature) and the step was solved by sparse LU instead.
    pub fallback: bool,
    /// The Krylov iteration from the warm start reached the iteration limit and the system was
    /// solved again from zero (`iterations` counts both attempts; see [`Bicgstab`]).
    pub restarted: bool,
}

/// A solve that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The iteration did not reach the tolerance.
    #[error("{method} did not converge in {iterations} iterations: relative residual {residual:e} > solver.ppe.tolerance = {tolerance:e}")]
    NoConvergence {
        /// Solver name.
        method: &'static str,
        /// Iterations done.
        iterations: usize,
        /// Relative residual reached.
        residual: f64,
        /// Tolerance asked for.
        tolerance: f64,
    },
    /// The factorisation failed (a singular matrix).
    #[error("{method} factorisation failed: {message}")]
    Factorisation {
        /// Solver name.
        method: &'static str,
        /// What faer reported.
        message: String,
    },
}

/// The pressure-solver seam: solves `A p = b` of an assembled [`PpeSystem`]; `p` holds the
/// initial guess on entry (iterative solvers warm-start from it) and the solution on exit.
pub trait PressureSolver: Send + std::fmt::Debug {
    /// The solver's name, for logs.
    fn name(&self) -> &'static str;
    /// Whether the solver needs a symmetric positive definite matrix ([`Cg`]): the Helmholtz
    /// step then assembles its symmetric form ([`crate::helmholtz`]). Default false.
    fn needs_symmetric(&self) -> bool {
        false
    }
    /// Solves `sys.a p = sys.rhs`.
    fn solve(&mut self, sys: &PpeSystem, p: &mut [f64]) -> Result<SolveInfo, SolveError>;

    /// Solves `sys.a x_k = rhs_k` for every column `k` (`sys.rhs` is not read), `x_k` the initial
    /// guess on entry and the solution on exit; stops at the first column that fails. By default
    /// the columns are solved one after the other by [`PressureSolver::solve`]; [`SparseLu`]
    /// factorises once for all of them and [`Bicgstab`] iterates them side by side. Either way
    /// each column has the bits its own `solve` gives.
    fn solve_columns(
        &mut self,
        sys: &mut PpeSystem,
        rhs: &[Vec<f64>],
        x: &mut [Vec<f64>],
    ) -> Result<Vec<SolveInfo>, SolveError> {
        let saved = std::mem::take(&mut sys.rhs);
        let mut infos = Vec::with_capacity(rhs.len());
        let mut result = Ok(());
        for (b, x) in rhs.iter().zip(x.iter_mut()) {
            sys.rhs.clone_from(b);
            match self.solve(sys, x) {
                Ok(info) => infos.push(info),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        sys.rhs = saved;
        result.map(|()| infos)
    }
}

/// BiCGSTAB with a Jacobi (diagonal) preconditioner ([`crate::krylov::bicgstab_jacobi`]: parallel,
/// the same bits for every thread count), warm-started from `p`; it stops when
/// `‖A p − b‖ ≤ max(tolerance ‖b‖, sys.abs_tolerance)`. A breakdown (a non-finite residual, seen
/// on a closed Newtonian channel whose right-hand side is rounding noise) is not a failure of the
/// flow: that step is solved by sparse LU instead and flagged ([`SolveInfo::fallback`]). A warm
/// start that reaches the iteration limit is solved again from zero and flagged
/// ([`SolveInfo::restarted`]; see `krylov_columns`).
#[derive(Debug, Clone)]
pub struct Bicgstab {
    /// Relative residual tolerance `‖A p − b‖/‖b‖`.
    pub tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

impl PressureSolver for Bicgstab {
    fn name(&self) -> &'static str {
        "bicgstab"
    }

    fn solve(&mut self, sys: &PpeSystem, p: &mut [f64]) -> Result<SolveInfo, SolveError> {
        let columns = &crate::krylov::bicgstab_jacobi_columns;
        let info = krylov_columns(
            "bicgstab",
            columns,
            self.tolerance,
            self.max_iterations,
            sys,
            &[&sys.rhs],
            vec![p],
        )?;
        Ok(info[0])
    }

    fn solve_columns(
        &mut self,
        sys: &mut PpeSystem,
        rhs: &[Vec<f64>],
        x: &mut [Vec<f64>],
    ) -> Result<Vec<SolveInfo>, SolveError> {
        let b: Vec<&[f64]> = rhs.iter().map(|b| &b[..]).collect();
        let xs: Vec<&mut [f64]> = x.iter_mut().map(|x| &mut x[..]).collect();
        let columns = &crate::krylov::bicgstab_jacobi_columns;
        krylov_columns(
            "bicgstab",
            columns,
            self.tolerance,
            self.max_iterations,
            sys,
            &b,
            xs,
        )
    }
}

/// BiCGSTAB with one V-cycle of a Ruge–Stüben algebraic-multigrid hierarchy as its right
/// preconditioner ([`crate::amg`], [`crate::krylov::bicgstab_amg`]), the hierarchy built afresh
/// from each step's matrix; otherwise as [`Bicgstab`]: warm-started from `p`, the same stopping
/// rule, a warm start that reaches the limit solved again from zero (with the same hierarchy),
/// a breakdown solved by sparse LU and flagged. The same bits for every thread count (tested).
#[derive(Debug, Clone)]
pub struct AmgBicgstab {
    /// Relative residual tolerance `‖A p − b‖/‖b‖`.
    pub tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// The hierarchy's settings.
    pub amg: crate::amg::AmgParams,
}

impl PressureSolver for AmgBicgstab {
    fn name(&self) -> &'static str {
        "bicgstab-amg"
    }

    fn solve(&mut self, sys: &PpeSystem, p: &mut [f64]) -> Result<SolveInfo, SolveError> {
        if sys.a.n == 0 {
            return Ok(SolveInfo::default());
        }
        let amg = crate::amg::Amg::new(&sys.a, self.amg);
        let columns = |a: &Csr, b: &[&[f64]], x: &mut [&mut [f64]], params| {
            crate::krylov::bicgstab_amg(a, &amg, b, x, params)
        };
        let info = krylov_columns(
            "bicgstab-amg",
            &columns,
            self.tolerance,
            self.max_iterations,
            sys,
            &[&sys.rhs],
            vec![p],
        )?;
        Ok(info[0])
    }
}

/// A Krylov iteration over several right-hand sides of one matrix ([`crate::krylov`]).
type KrylovColumns<'a> =
    &'a dyn Fn(
        &Csr,
        &[&[f64]],
        &mut [&mut [f64]],
        crate::krylov::KrylovParams,
    ) -> Vec<Result<crate::krylov::KrylovInfo, crate::krylov::KrylovError>>;

/// Solves `sys.a x_k = b_k` for every column by `iterate` to relative residual `tolerance`
/// (with `sys.abs_tolerance`), each column's outcome by [`finish`]; stops at the first column
/// that fails. An empty system has nothing to solve.
///
/// A column warm-started from a non-zero guess that reaches the iteration limit with finite
/// iterates is solved once more from zero, alone, and flagged ([`SolveInfo::restarted`]; its
/// `iterations` count both attempts). BiCGSTAB can stagnate from a warm start where it
/// converges from zero: on the benchmark die at ny = 40 (ISPH, Re = 10, step 814) the previous
/// step's pressure stalled at a relative residual of 1.8e-5 for 1 000 iterations and broke down
/// at 1 007, while the zero start converged in 148 (verification/STUDIES.md). A solve that
/// converges at the first attempt is untouched, so is every bit of a run that never reaches
/// the limit; one that fails from zero as well is still an error.
fn krylov_columns(
    method: &'static str,
    iterate: KrylovColumns,
    tolerance: f64,
    max_iterations: usize,
    sys: &PpeSystem,
    b: &[&[f64]],
    mut xs: Vec<&mut [f64]>,
) -> Result<Vec<SolveInfo>, SolveError> {
    use crate::krylov::KrylovError;
    if sys.a.n == 0 {
        return Ok(vec![SolveInfo::default(); b.len()]);
    }
    let params = krylov_params(tolerance, max_iterations, sys);
    let warm: Vec<bool> = xs.iter().map(|x| x.iter().any(|&v| v != 0.0)).collect();
    let mut results = iterate(&sys.a, b, &mut xs, params);
    let mut restarted = vec![false; b.len()];
    for k in 0..b.len() {
        let Err(KrylovError::NoConvergence {
            iterations,
            residual_norm,
        }) = results[k]
        else {
            continue;
        };
        if !(warm[k] && residual_norm.is_finite() && xs[k].iter().all(|v| v.is_finite())) {
            continue;
        }
        xs[k].fill(0.0);
        let again = iterate(&sys.a, &b[k..=k], &mut xs[k..=k], params)
            .pop()
            .expect("one column");
        results[k] = match again {
            Ok(info) => Ok(crate::krylov::KrylovInfo {
                iterations: iterations + info.iterations,
                ..info
            }),
            Err(KrylovError::NoConvergence {
                iterations: more,
                residual_norm,
            }) => Err(KrylovError::NoConvergence {
                iterations: iterations + more,
                residual_norm,
            }),
            Err(KrylovError::Breakdown { iterations: more }) => Err(KrylovError::Breakdown {
                iterations: iterations + more,
            }),
        };
        restarted[k] = true;
    }
    results
        .into_iter()
        .zip(b.iter().zip(xs))
        .zip(restarted)
        .map(|((result, (b, x)), restarted)| {
            finish(method, tolerance, &sys.a, b, x, result)
                .map(|info| SolveInfo { restarted, ..info })
        })
        .collect()
}

/// The stopping rule of a Krylov solve of `sys` to relative residual `tolerance`.
fn krylov_params(
    tolerance: f64,
    max_iterations: usize,
    sys: &PpeSystem,
) -> crate::krylov::KrylovParams {
    crate::krylov::KrylovParams {
        rel_tolerance: tolerance,
        abs_tolerance: sys.abs_tolerance,
        max_iterations,
    }
}

/// A Krylov solve's outcome from the iteration's: a breakdown (or a non-finite iterate) is
/// solved again by sparse LU and flagged, a converged solve reports its recomputed residual.
fn finish(
    method: &'static str,
    tolerance: f64,
    a: &Csr,
    b: &[f64],
    p: &mut [f64],
    result: Result<crate::krylov::KrylovInfo, crate::krylov::KrylovError>,
) -> Result<SolveInfo, SolveError> {
    use crate::krylov::KrylovError;
    let broke = match &result {
        Ok(_) => !p.iter().all(|v| v.is_finite()),
        Err(KrylovError::Breakdown { .. }) => true,
        Err(KrylovError::NoConvergence { residual_norm, .. }) => {
            !residual_norm.is_finite() || !p.iter().all(|v| v.is_finite())
        }
    };
    if broke {
        let mut lu = SparseLu::default();
        let (factor, reused) = lu.factorise(a)?;
        let mut info = SparseLu::solve_with(&factor, a, b, p, reused)?;
        info.fallback = true;
        return Ok(info);
    }
    match result {
        Ok(info) => Ok(SolveInfo {
            iterations: info.iterations,
            residual: a.relative_residual(p, b),
            ..Default::default()
        }),
        Err(KrylovError::NoConvergence { iterations, .. })
        | Err(KrylovError::Breakdown { iterations }) => Err(SolveError::NoConvergence {
            method,
            iterations,
            residual: a.relative_residual(p, b),
            tolerance,
        }),
    }
}

/// The conjugate-gradient method with a Jacobi preconditioner ([`crate::krylov::cg_jacobi_columns`]:
/// parallel, the same bits for every thread count), for symmetric positive definite systems
/// only: one matrix–vector product an iteration where BiCGSTAB takes two. Warm-started from
/// the initial guess; it stops when `‖A x − b‖ ≤ max(tolerance ‖b‖, sys.abs_tolerance)`. A
/// breakdown (a curvature `(p, A p) ≤ 0` or a non-finite scalar) is solved by sparse LU
/// instead and flagged ([`SolveInfo::fallback`]). The Helmholtz step's symmetric form is its
/// one user (`solver.helmholtz_method = "cg"`); the PPE's wall rows are not symmetric.
#[derive(Debug, Clone)]
pub struct Cg {
    /// Relative residual tolerance `‖A x − b‖/‖b‖`.
    pub tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

impl PressureSolver for Cg {
    fn name(&self) -> &'static str {
        "cg"
    }

    fn needs_symmetric(&self) -> bool {
        true
    }

    fn solve(&mut self, sys: &PpeSystem, p: &mut [f64]) -> Result<SolveInfo, SolveError> {
        let columns = &crate::krylov::cg_jacobi_columns;
        let info = krylov_columns(
            "cg",
            columns,
            self.tolerance,
            self.max_iterations,
            sys,
            &[&sys.rhs],
            vec![p],
        )?;
        Ok(info[0])
    }

    fn solve_columns(
        &mut self,
        sys: &mut PpeSystem,
        rhs: &[Vec<f64>],
        x: &mut [Vec<f64>],
    ) -> Result<Vec<SolveInfo>, SolveError> {
        let b: Vec<&[f64]> = rhs.iter().map(|b| &b[..]).collect();
        let xs: Vec<&mut [f64]> = x.iter_mut().map(|x| &mut x[..]).collect();
        let columns = &crate::krylov::cg_jacobi_columns;
        krylov_columns(
            "cg",
            columns,
            self.tolerance,
            self.max_iterations,
            sys,
            &b,
            xs,
        )
    }
}

/// faer's sparse LU, its symbolic factorisation reused while the sparsity pattern is unchanged.
///
/// The CSR matrix of `A` is the compressed-column matrix of `Aᵀ`, so `Aᵀ` is factorised without a
/// copy and `A p = b` solved as a transposed solve.
#[derive(Debug, Default)]
pub struct SparseLu {
    symbolic: Option<(
        Vec<usize>,
        Vec<usize>,
        faer::sparse::linalg::solvers::SymbolicLu<usize>,
    )>,
}

impl SparseLu {
    /// The numeric factorisation of `Aᵀ` (the symbolic one reused while the pattern is
    /// unchanged) and whether the symbolic one was reused. `a` has at least one row.
    fn factorise(
        &mut self,
        a: &Csr,
    ) -> Result<(faer::sparse::linalg::solvers::Lu<usize, f64>, bool), SolveError> {
        use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
        use faer::sparse::{SparseRowMatRef, SymbolicSparseRowMatRef};
        let n = a.n;
        let sym = SymbolicSparseRowMatRef::new_checked(n, n, &a.row_ptr, None, &a.col);
        let mat_t = SparseRowMatRef::new(sym, &a.val).transpose();
        let reused = matches!(&self.symbolic, Some((rp, c, _)) if *rp == a.row_ptr && *c == a.col);
        if !reused {
            let s =
                SymbolicLu::try_new(mat_t.symbolic()).map_err(|e| lu_failed(format!("{e:?}")))?;
            self.symbolic = Some((a.row_ptr.clone(), a.col.clone(), s));
        }
        let symbolic = self.symbolic.as_ref().expect("set above").2.clone();
        let lu =
            Lu::try_new_with_symbolic(symbolic, mat_t).map_err(|e| lu_failed(format!("{e:?}")))?;
        Ok((lu, reused))
    }

    /// `p = A⁻¹ b` by the factorisation of `Aᵀ` (a transposed solve), its residual checked.
    fn solve_with(
        lu: &faer::sparse::linalg::solvers::Lu<usize, f64>,
        a: &Csr,
        b: &[f64],
        p: &mut [f64],
        reused: bool,
    ) -> Result<SolveInfo, SolveError> {
        use faer::linalg::solvers::SolveCore;
        use faer::{Conj, MatMut};
        p.copy_from_slice(b);
        lu.solve_transpose_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(p, a.n, 1),
        );
        let residual = a.relative_residual(p, b);
        if !residual.is_finite() {
            return Err(lu_failed(format!(
                "non-finite solution (residual {residual})"
            )));
        }
        Ok(SolveInfo {
            iterations: 1,
            residual,
            symbolic_reused: reused,
            ..Default::default()
        })
    }
}

/// A failed sparse LU factorisation or solve.
fn lu_failed(message: String) -> SolveError {
    SolveError::Factorisation {
        method: "lu",
        message,
    }
}

impl PressureSolver for SparseLu {
    fn name(&self) -> &'static str {
        "lu"
    }

    fn solve(&mut self, sys: &PpeSystem, p: &mut [f64]) -> Result<SolveInfo, SolveError> {
        if sys.a.n == 0 {
            return Ok(SolveInfo::default());
        }
        let (lu, reused) = self.factorise(&sys.a)?;
        Self::solve_with(&lu, &sys.a, &sys.rhs, p, reused)
    }

    /// One factorisation for every column (the later columns report the symbolic
    /// factorisation reused, as their own `solve` after the first would).
    fn solve_columns(
        &mut self,
        sys: &mut PpeSystem,
        rhs: &[Vec<f64>],
        x: &mut [Vec<f64>],
    ) -> Result<Vec<SolveInfo>, SolveError> {
        if sys.a.n == 0 {
            return Ok(vec![SolveInfo::default(); rhs.len()]);
        }
        let (lu, reused) = self.factorise(&sys.a)?;
        rhs.iter()
            .zip(x.iter_mut())
            .enumerate()
            .map(|(k, (b, x))| Self::solve_with(&lu, &sys.a, b, x, reused || k > 0))
            .collect()
    }
}

/// The slow, obviously correct reference: dense Gaussian elimination with partial pivoting
/// (nalgebra), for tests on small systems.
#[derive(Debug, Default, Clone)]
pub struct DenseLu;

impl PressureSolver for DenseLu {
    fn name(&self) -> &'static str {
        "dense-lu"
    }

    fn solve(&mut self, sys: &PpeSystem, p: &mut [f64]) -> Result<SolveInfo, SolveError> {
        let (a, b) = (&sys.a, &sys.rhs[..]);
        let n = a.n;
        let m = nalgebra::DMatrix::from_row_slice(n, n, &a.to_dense());
        let x = m
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(b))
            .ok_or_else(|| SolveError::Factorisation {
                method: "dense-lu",
                message: "singular matrix".into(),
            })?;
        p.copy_from_slice(x.as_slice());
        Ok(SolveInfo {
            iterations: 1,
            residual: a.relative_residual(p, b),
            ..Default::default()
        })
    }
}
