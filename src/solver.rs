//! The SPH solver: weakly compressible (WSPH, thesis §3.5, physics.md §5.1) or incompressible by
//! projection (ISPH, thesis §3.5, physics.md §5.2). Both share every pass but the pressure.
//!
//! One WSPH step `n → n+1` of the leapfrog predictor–corrector, in this order:
//! 1. predictor: `x^{n+½} = xⁿ + ½Δt v̂ⁿ` (fluid), `ρ^{n+½} = ρⁿ + ½Δt kⁿ` (all);
//! 2. neighbour lists at `x^{n+½}`;
//! 3. pressure from the EOS `p = p0 + c²(ρ − ρ0)`;
//! 4. boundary velocities for the viscous and velocity-gradient sums: zero (thesis); mirrored,
//!    `v_b = −v(q_b)` with `v(q_b)` interpolated (linear MLS) at the reflection `q_b` of the
//!    boundary particle across its wall; or extrapolated (default) by the no-slip quadratic fit
//!    of [`crate::operators::PointNeighbourhood::extrapolate_no_slip`] around `q_b`;
//! 5. elastic stress (elastic laws, or Cases 1–2): `L = Σ V_j (v_j − v_i) ⊗ ∇W` (3.16), made
//!    traceless when `deviatoric_gradient` is set (`L − ½ tr L I`), `A = L + Lᵀ`, `DA/Dt` by the rate scheme, `ε = T(L, DA/Dt) − μA`;
//! 6. momentum (fluid): Case 3: `a = −(1/ρ)∇p (3.16) + (μ/ρ)∇²v (3.37) + (1/ρ)∇·ε (3.18) + F`
//!    (with `pressure_gradient = symmetric` the pressure term is the product form
//!    `Σ m_j (p_i/ρ_i² + p_j/ρ_j²)∇W` in every Case; with `surface_pressure = mirror` free-surface
//!    particles carry p = 0 and use the mirror (4.1));
//!    Case 2: `−(1/ρ)∇p (3.16) + (1/ρ)∇·(μA + ε) (3.18) + F`; Case 1: `(1/ρ)∇·(−pI + μA + ε) (3.18) + F`;
//!    Case 4: `−(1/ρ)∇p (3.16) + (1/ρ)∇·T + F` with `∇·T` expanded by the chain rule from `L` (3.16)
//!    and the Hessians of v (3.36) in one loop (see `expanded_divergence_pass`);
//! 7. `v^{n+1} = vⁿ + Δt a` (fluid; boundary particles keep v = 0);
//! 8. corrector: `k^{n+1} = ρ Σ V_j (v_i − v_j)·∇W` (continuity, all particles; for a moving
//!    between a boundary particle b and a moving one only the wall-normal part `n_b (n_b·v_ij)` of
//!    the relative velocity counts, so that sliding along a wall and past its end — the die exit —
//!    neither expands the fluid nor compresses the wall) and the XSPH velocity
//!    `v̂ = v − ε_X Σ_j (v_i − v_j) W_ij / Σ_j W_ij` (self term in the denominator), both from
//!    `v^{n+1}` at `x^{n+½}`; then `x^{n+1} = x^{n+½} + ½Δt v̂^{n+1}`, `ρ^{n+1} = ρ^{n+½} + ½Δt k^{n+1}`.
//!
//! An ISPH step (Cummins & Rudman's projection, [`Projection`]) is the same leapfrog with the
//! pressure taken out of steps 3 and 6 and a projection between 7 and 8:
//! - 1–2 as above: the predicted positions are the midpoint `x^{n+½} = xⁿ + ½Δt v̂ⁿ` (the thesis
//!   predicts `x* = xⁿ + Δt vⁿ`; the midpoint makes the position update below, the thesis's
//!   `x^{n+1} = xⁿ + ½Δt (v̂ⁿ + v̂^{n+1})`, the same leapfrog as WSPH's);
//! - 3: no equation of state; densities stay ρ0;
//! - 6–7: `v* = vⁿ + Δt (a − (−∇p/ρ) term)`, the same stress-divergence code without its pressure
//!   term (Cases 2–4; Case 1 folds p into the stress and is WSPH only);
//! - 7a: the PPE `∇·(∇p/ρ0) = ∇·v*/Δt` ([`crate::ppe`]: the Laplacian (3.37) on the left, on the
//!   right the fluid's own divergence (3.17) over moving neighbours; walls carry the Neumann
//!   condition `∂p/∂n = ρ0 v*·n/Δt`), p = 0 at free-surface particles and the inflow buffer,
//!   solved by the [`PressureSolver`] warm-started from the last pressure;
//! - 7b: `v^{n+1} = v* − (Δt/ρ0)∇p` with the difference-form gradient (3.16) and the mirror (4.1)
//!   at free-surface particles (the product form is WSPH only);
//! - 8: the corrector as above; its continuity sum is `−ρ0 ∇·v^{n+1}`, recorded as the divergence
//!   left after projection ([`ProjectionStep::max_divergence_dt`]) and then discarded (ρ = ρ0).
//!
//! The run guard of ISPH watches the number density `n_i = Σ_j W_ij` instead of ρ (`n_0` the
//! largest fluid number density after the first step): a fluid particle off the free surface
//! compressed to `n_i/n_0 − 1 > max_density_deviation`, or one whose support holds no surface
//! particle expanded to `n_i/n_0 − 1 < −max_density_deviation`, stops the run.
//!
//! Every pass writes per-particle results only, so the state after a step is the same whatever
//! the thread count (the pressure solves run serially).

use crate::constitutive::{ConstitutiveLaw, RateScheme};
use crate::kernel::Kernel;
use crate::neighbours::{CellList, Domain, NeighbourError, NeighbourList};
use crate::operators::{
    div_over_rho_at, for_each_particle, grad_over_rho_symmetric_at, gradient_at,
    mirror_pressure_gradient_at, momentum_sums_at, second_derivative_at, PairTable, ParticleTerms,
    PointNeighbourhood, SphContext,
};
use crate::particles::{Kind, Particles};
use crate::ppe::{PpeInfo, PpeSystem, PressureSolver, SolveError, SolveInfo};
use crate::scene::{PressureGradient, Psi1Treatment, SurfacePressure, WallPressure, WallVelocity};
use nalgebra::{Matrix2, Vector2};
use rayon::prelude::*;

/// Wall or dummy particle.
#[inline(always)]
fn is_boundary(k: Kind) -> bool {
    matches!(k, Kind::Wall | Kind::Dummy)
}

/// `m − ½ tr(m) I` when `traceless`, else `m`: the projection of `deviatoric_gradient`.
#[inline(always)]
fn deviatoric_if(traceless: bool, m: Matrix2<f64>) -> Matrix2<f64> {
    if traceless {
        m - Matrix2::identity() * (0.5 * m.trace())
    } else {
        m
    }
}

/// The operator context of a pass: the particles, the neighbour lists and their kernel terms,
/// borrowed field by field (so that the pass can write its own workspace arrays meanwhile).
macro_rules! pass_ctx {
    ($s:ident) => {
        $s.particles.ctx(
            $s.kernel,
            $s.params.h,
            $s.domain,
            &$s.neighbours,
            Some(&$s.pairs),
        )
    };
}

/// See [`Sph::escape_box`].
fn escape_box(x: &[Vector2<f64>]) -> (Vector2<f64>, Vector2<f64>) {
    let mut lo = Vector2::repeat(f64::INFINITY);
    let mut hi = Vector2::repeat(f64::NEG_INFINITY);
    for p in x {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let margin = Vector2::repeat(0.5 * (hi - lo).max());
    (lo - margin, hi + margin)
}

thread_local! {
    /// Per-thread candidate buffer for the boundary-velocity fits (no allocation per particle).
    static SCRATCH: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Numerical parameters of a WSPH run (derived from the scene).
#[derive(Clone, Debug, PartialEq)]
pub struct SphParams {
    /// Smoothing length \[m\].
    pub h: f64,
    /// Sound speed \[m/s\].
    pub c: f64,
    /// Reference density \[kg/m³\].
    pub rho0: f64,
    /// Background pressure \[Pa\].
    pub p0: f64,
    /// Body force on fluid particles \[N/kg\].
    pub body_force: Vector2<f64>,
    /// XSPH coefficient.
    pub xsph_epsilon: f64,
    /// Boundary velocity treatment.
    pub wall_velocity: WallVelocity,
    /// Stress-divergence Case (1, 2 or 3).
    pub case: u8,
    /// Guard: largest allowed |ρ − ρ0|/ρ0.
    pub max_density_deviation: f64,
    /// Evaluate the elastic stress from the deviatoric velocity gradient `L − ½ tr(L) I`.
    pub deviatoric_gradient: bool,
    /// The body force acts on fluid particles with x below this \[m\] (die: the exit;
    /// channel: infinity).
    pub body_force_x_max: f64,
    /// Free-surface detection fraction β (`n_i < β n_ref`); `None`: no free surface.
    pub free_surface: Option<f64>,
    /// Interior pressure gradient: difference form (3.16) or product form.
    pub pressure_gradient: PressureGradient,
    /// Pressure treatment of free-surface particles.
    pub surface_pressure: SurfacePressure,
    /// Density and pressure of wall and dummy particles.
    pub wall_pressure: WallPressure,
    /// Die inflow and outflow; `None`: none (closed or periodic domain).
    pub open: Option<OpenBoundary>,
    /// Time treatment of the law's `DA/Dt` term: lagged in the stress, or semi-implicit in the
    /// velocity step ([`crate::helmholtz`]; Cases 1–3).
    pub psi1_treatment: Psi1Treatment,
}

/// Inflow buffer and outflow limit of a die (physics.md §5.3 leaves the inflow open; this is the
/// choice made here).
///
/// The buffer is a block of `Inflow` particles upstream of the inlet x = `inlet_x`, in rows at the
/// fluid's initial y positions. Every step each buffer particle takes a velocity `(v_x(y), 0)` and
/// a density from the fluid just downstream ([`InflowProfile`]) and moves along x with the
/// x-component of its XSPH velocity, as it will once it is fluid (so a row's spacing does not
/// change as it crosses the inlet; with XSPH a particle's motion differs from its velocity by up
/// to 13 % in the die's core at h = 0.32 H). When a buffer particle
/// crosses the inlet it becomes fluid and a copy of it (same y, velocity, density, mass and
/// stress history) is inserted `buffer_length` upstream, so the buffer stays full. Particles
/// beyond x = `outlet_x` are removed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenBoundary {
    /// Inlet position \[m\].
    pub inlet_x: f64,
    /// Buffer length (columns × dx) \[m\].
    pub buffer_length: f64,
    /// Probe distance downstream of the inlet (the profile station) \[m\].
    pub probe_distance: f64,
    /// Outflow limit \[m\].
    pub outlet_x: f64,
    /// Die width (walls at y = 0 and y = width) \[m\].
    pub width: f64,
    /// The slab `[x0, x1)` of the die over which the developed profile's mean velocity and the
    /// buffer density are measured \[m\].
    pub slab: (f64, f64),
    /// How the buffer velocity is set.
    pub profile: InflowProfile,
}

/// How the inflow buffer's velocity is set (die).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InflowProfile {
    /// The fully developed slit profile `v_x = 6ū y(H − y)/H²`, exact for the rectilinear die flow
    /// of the second-order fluid (physics.md §3.7: the Newtonian profile), with `ū = Σ m v_x / Σ m`
    /// and `ρ` the means over the fluid in a slab around the profile station (`OpenBoundary::slab`).
    /// Measuring far downstream of the inlet keeps the buffer from following its own push (a slab
    /// next to the inlet made the buffer a pump: the die filled up in tests). During start-up it
    /// imposes a parabolic profile where the die flow is still plug-like.
    #[default]
    Developed,
    /// Row by row: `v = (v_x(q), 0)`, `ρ = ρ(q)`, linear MLS interpolations of the fluid at the probe
    /// point `q = (inlet + d, y_i)` with `d` the distance to the profile station: the die's own
    /// discrete profile, through the start-up too.
    Probe,
}

/// Particles moved across the open boundaries by one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OpenBoundaryInfo {
    /// Buffer particles that became fluid (and as many inserted upstream).
    pub converted: usize,
    /// Particles removed past the outflow limit.
    pub removed: usize,
}

/// Everything of a solver that carries over from one step to the next, for checkpoints: the
/// particles, the clock, the rates the predictor of the next step uses (`v̂`, `k = Dρ/Dt`), the
/// lagged rate-of-deformation tensor and the stresses, the number density the next free-surface
/// detection reads, the body force (a die's controller changes it) and the ISPH guard's
/// reference `n0`. Scratch (cell lists, neighbour lists, pair terms, buffers) is not part of it:
/// each step recomputes it before reading it. A solver restored from its state continues to the
/// same bits as the original (tested, `tests/checkpoint.rs`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverState {
    /// The particles.
    pub particles: Particles,
    /// Time \[s\].
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Pair interactions visited so far.
    pub pair_visits: u64,
    /// Largest density deviation seen.
    pub max_density_deviation_seen: f64,
    /// The guard's escape box (from the initial particles).
    pub escape_box: (Vector2<f64>, Vector2<f64>),
    /// Body force \[m/s²\].
    pub body_force: Vector2<f64>,
    /// XSPH velocity v̂ of the last corrector.
    pub v_hat: Vec<Vector2<f64>>,
    /// Density rate of the last corrector.
    pub drho: Vec<f64>,
    /// Velocities seen by the sums (boundary: extrapolated).
    pub v_eff: Vec<Vector2<f64>>,
    /// The lagged tensor A of the last step.
    pub a_prev: Vec<Matrix2<f64>>,
    /// Total stress of the last step.
    pub stress: Vec<Matrix2<f64>>,
    /// Elastic stress of the last step.
    pub eps: Vec<Matrix2<f64>>,
    /// Acceleration of the last step.
    pub acc: Vec<Vector2<f64>>,
    /// Expanded stress divergence of the last step (Case 4).
    pub div_t: Vec<Vector2<f64>>,
    /// Gradient of the lagged A (Case 4).
    pub grad_a_prev: Vec<[Matrix2<f64>; 2]>,
    /// Number density of the last corrector.
    pub number_density: Vec<f64>,
    /// Whether `number_density` is current.
    pub number_density_valid: bool,
    /// Free-surface flags of the last step.
    pub surface: Vec<bool>,
    /// Open-boundary traffic of the last step.
    pub open_info: OpenBoundaryInfo,
    /// ISPH: the number-density reference of the guard, once set.
    pub n0: Option<f64>,
}

/// Why a state cannot be restored into a solver.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StateError {
    /// An array of the state has a length other than the particle count.
    #[error("checkpoint state: `{field}` has {len} entries for {particles} particles")]
    Length {
        /// Which array.
        field: &'static str,
        /// Its length.
        len: usize,
        /// The particle count.
        particles: usize,
    },
    /// An ISPH state restored into a WSPH solver or the reverse.
    #[error("checkpoint state: the state is of an {state} solver, the scene's is {solver}")]
    Solver {
        /// The state's solver kind.
        state: &'static str,
        /// The solver's kind.
        solver: &'static str,
    },
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Instability {
    /// A field became NaN or infinite, or left its allowed range.
    #[error("step {step}, t = {time:.6e} s: particle {particle} ({kind:?}) at x = {x:.4e} m, y = {y:.4e} m: {field} = {value:e} ({why})")]
    Field {
        /// Step number (1-based) that produced the value.
        step: usize,
        /// Time after the step \[s\].
        time: f64,
        /// Particle index.
        particle: usize,
        /// Its kind.
        kind: Kind,
        /// Its position \[m\] (NaN when the position itself is not finite).
        x: f64,
        /// \[m\]
        y: f64,
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What is wrong.
        why: &'static str,
    },
    /// The neighbour search failed (e.g. a particle far outside the flow).
    #[error("step {step}: neighbour search: {source}")]
    Neighbours {
        /// Step number.
        step: usize,
        /// The search error.
        source: NeighbourError,
    },
    /// The semi-implicit velocity solve failed ([`crate::helmholtz`]).
    #[error("step {step}, t = {time:.6e} s: semi-implicit velocity solve ({unknowns} unknowns): {source}")]
    Helmholtz {
        /// Step number.
        step: usize,
        /// Time at the start of the step \[s\].
        time: f64,
        /// Unknowns of the system.
        unknowns: usize,
        /// The solver's error.
        source: SolveError,
    },
    /// The pressure Poisson equation could not be solved (ISPH).
    #[error(
        "step {step}, t = {time:.6e} s: pressure Poisson equation ({unknowns} unknowns): {source}"
    )]
    Pressure {
        /// Step number.
        step: usize,
        /// Time at the start of the step \[s\].
        time: f64,
        /// Unknowns of the system.
        unknowns: usize,
        /// The solver's error.
        source: SolveError,
    },
}

/// The projection of ISPH: the pressure solver and its workspace.
#[derive(Debug)]
pub struct Projection {
    /// The pressure solver (BiCGSTAB or sparse LU, [`crate::ppe`]).
    pub solver: Box<dyn PressureSolver>,
    /// RMS relative volume change per step an iterative solve may leave
    /// ([`crate::ppe::PpeInput::volume_tolerance`]) \[–\].
    pub volume_tolerance: f64,
    sys: PpeSystem,
    div: Vec<f64>,
    normal: Vec<Vector2<f64>>,
    rows: Vec<f64>,
    /// Largest fluid number density after the first step, the guard's reference `n_0`.
    n0: Option<f64>,
    last: Option<ProjectionStep>,
}

impl Projection {
    /// A projection solved by `solver`, iterative solves allowed to stop at an RMS volume change
    /// `volume_tolerance` per step.
    pub fn new(solver: Box<dyn PressureSolver>, volume_tolerance: f64) -> Self {
        Projection {
            solver,
            volume_tolerance,
            sys: PpeSystem::default(),
            div: Vec::new(),
            normal: Vec::new(),
            rows: Vec::new(),
            n0: None,
            last: None,
        }
    }

    /// The last assembled system (for tests and benchmarks of the solvers on real matrices).
    pub fn system(&self) -> &PpeSystem {
        &self.sys
    }
}

/// What the projection of one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProjectionStep {
    /// The assembly.
    pub ppe: PpeInfo,
    /// The solve.
    pub solve: SolveInfo,
    /// `max |∇·v^{n+1}| Δt` over fluid particles off the free surface, after the projection
    /// (the continuity sum of the corrector) \[–\]: the relative volume change one step leaves.
    pub max_divergence_dt: f64,
    /// `max |n_i/n_0 − 1|` over fluid particles off the free surface none of whose neighbours is
    /// on it (the number-density drift where the support is full) \[–\].
    pub max_number_density_drift: f64,
    /// Wall time of the PPE assembly this step \[s\] (not deterministic; excluded from
    /// per-step logs).
    pub assemble_seconds: f64,
    /// Wall time of the pressure solve this step \[s\] (not deterministic).
    pub solve_seconds: f64,
}

/// The pressure-gradient operator of the momentum equation, the same for WSPH and for the ISPH
/// velocity correction.
#[derive(Clone, Copy, Debug)]
struct PressureGradientRule {
    /// The product form instead of the difference form (3.16).
    symmetric: bool,
    /// Free-surface particles use the zero-pressure mirror (4.1).
    mirror: bool,
}

impl PressureGradientRule {
    /// `(∇p)_i`: at a free-surface particle with the mirror `2 Σ V_j p_j ∇W` (4.1); otherwise
    /// `Σ V_j (p_j − p_i)∇W` (3.16) or `ρ_i Σ m_j (p_i/ρ_i² + p_j/ρ_j²)∇W`.
    #[inline(always)]
    fn at<K: Kernel>(
        &self,
        ctx: &SphContext<K>,
        i: usize,
        p: &[f64],
        surface: &[bool],
    ) -> Vector2<f64> {
        if self.mirror && surface[i] {
            mirror_pressure_gradient_at(ctx, i, p)
        } else if self.symmetric {
            grad_over_rho_symmetric_at(ctx, i, p) * ctx.rho[i]
        } else {
            gradient_at(ctx, i, p)
        }
    }
}

/// The SPH solver (WSPH, or ISPH with a [`Projection`]): particles, workspace, and the seams
/// (kernel, law, rate scheme; the pressure solver of the projection).
#[derive(Debug)]
pub struct Sph<K: Kernel, C: ConstitutiveLaw, R: RateScheme> {
    /// Kernel.
    pub kernel: K,
    /// Constitutive law.
    pub law: C,
    /// Rate scheme for DA/Dt.
    pub rate: R,
    /// Parameters.
    pub params: SphParams,
    /// Topology.
    pub domain: Domain,
    /// Particle state.
    pub particles: Particles,
    /// Simulated time \[s\].
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Pair interactions evaluated so far (the neighbour-list entries of the rows each pass visits,
    /// summed over passes and steps; the wall-pressure and wall-velocity fits are not counted), for
    /// benchmarks.
    pub pair_visits: u64,
    /// Wall time per pass so far, for benchmarks.
    pub pass_times: PassTimes,
    max_density_deviation_seen: f64,
    /// The box a fluid particle must stay in (`lo`, `hi`) \[m\]: the initial particles' bounding
    /// box widened on every side by half its larger side (see [`Sph::escape_box`]).
    escape_box: (Vector2<f64>, Vector2<f64>),
    cells: CellList,
    /// The moving particles (fluid, inflow) in the cells of `cells`, for the wall-velocity fits.
    moving_cells: CellList,
    neighbours: NeighbourList,
    /// Kernel terms of `neighbours` (recomputed with every search).
    pairs: PairTable,
    /// Per-particle factors of the momentum and continuity sums (recomputed in each).
    terms: ParticleTerms,
    /// Unit wall normal `(mirror − x)/|mirror − x|` of each boundary particle (zero for the
    /// others), for the continuity pass (recomputed in it).
    wall_normal: Vec<Vector2<f64>>,
    /// XSPH velocity v̂ (fluid; zero for boundary particles).
    v_hat: Vec<Vector2<f64>>,
    /// Density rate k = Dρ/Dt.
    drho: Vec<f64>,
    /// Velocities seen by viscous and gradient sums (boundary: per `wall_velocity`).
    v_eff: Vec<Vector2<f64>>,
    /// A = L + Lᵀ of the last elastic pass (the lagged scheme's Aⁿ⁻¹).
    a_prev: Vec<Matrix2<f64>>,
    /// Elastic stress ε (Case 3) or the full divergence argument (Cases 1, 2).
    stress: Vec<Matrix2<f64>>,
    /// Elastic stress ε of the last pass, for output.
    eps: Vec<Matrix2<f64>>,
    acc: Vec<Vector2<f64>>,
    /// Case 4: `∇·T` at each fluid particle from the expanded form.
    div_t: Vec<Vector2<f64>>,
    /// Case 4: `∂_x A`, `∂_y A` of the last pass (the lagged scheme's previous values).
    grad_a_prev: Vec<[Matrix2<f64>; 2]>,
    /// Case 4: velocity components as scalar fields, for the Hessians (3.36).
    vx: Vec<f64>,
    vy: Vec<f64>,
    /// Number density Σ_j W_ij (with the self term) from the last continuity/XSPH pass (zero at
    /// boundary particles unless `wall_pressure = continuity`: nothing reads it there).
    number_density: Vec<f64>,
    /// Whether `number_density` belongs to the current particles (false before the first step).
    number_density_valid: bool,
    /// Free-surface flags of the last step.
    surface: Vec<bool>,
    /// Detection candidates (fluid particles), a reused buffer.
    fluid_flag: Vec<bool>,
    /// Open-boundary traffic of the last step.
    open_info: OpenBoundaryInfo,
    /// Reused buffer of the wall pressures.
    wall_scratch: Vec<f64>,
    /// Reused buffers of the open boundaries: the inflow probe's candidates, the converted
    /// buffer particles, the particles kept.
    open_candidates: Vec<u32>,
    open_spawn: Vec<usize>,
    open_keep: Vec<bool>,
    /// ISPH: the projection; `None`: WSPH (pressure from the equation of state).
    projection: Option<Projection>,
    /// Semi-implicit `DA/Dt`: the velocity solve's LU and the velocities before the update.
    helmholtz: crate::ppe::SparseLu,
    v_before: Vec<Vector2<f64>>,
    last_helmholtz: Option<crate::helmholtz::HelmholtzInfo>,
}

/// The passes of a step, by the names of [`Sph::pipeline`], for the timers of [`PassTimes`].
pub const PASSES: [&str; 14] = [
    "predictor",
    "neighbours",
    "free-surface",
    "pressure",
    "wall-velocity",
    "stress",
    "expanded-divergence",
    "momentum",
    "helmholtz",
    "projection",
    "inflow-buffer",
    "continuity+xsph",
    "corrector",
    "open-boundaries",
];

/// Wall time spent in each pass of [`PASSES`] over all steps so far \[s\] (`momentum` includes
/// the velocity update, `corrector` the second half drift and the run guard), for benchmarks. Timing does not
/// touch the state: the results are the same with or without it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PassTimes {
    seconds: [f64; PASSES.len()],
}

impl PassTimes {
    fn add(&mut self, pass: &str, since: std::time::Instant) {
        let k = PASSES
            .iter()
            .position(|&p| p == pass)
            .expect("a pass of PASSES");
        self.seconds[k] += since.elapsed().as_secs_f64();
    }

    /// `(pass, seconds)` for every pass that took any time, in step order.
    pub fn nonzero(&self) -> Vec<(&'static str, f64)> {
        PASSES
            .iter()
            .zip(self.seconds)
            .filter(|(_, s)| *s > 0.0)
            .map(|(&p, s)| (p, s))
            .collect()
    }

    /// Sum over the passes \[s\].
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }
}

impl<K: Kernel, C: ConstitutiveLaw, R: RateScheme> Sph<K, C, R> {
    /// A solver over `particles` at t = 0 (particles at rest unless set otherwise).
    pub fn new(
        kernel: K,
        law: C,
        rate: R,
        params: SphParams,
        domain: Domain,
        particles: Particles,
    ) -> Self {
        let escape_box = escape_box(&particles.x);
        let n = particles.len();
        Sph {
            kernel,
            law,
            rate,
            params,
            domain,
            particles,
            time: 0.0,
            steps: 0,
            pair_visits: 0,
            pass_times: PassTimes::default(),
            max_density_deviation_seen: 0.0,
            escape_box,
            cells: CellList::new(),
            moving_cells: CellList::new(),
            neighbours: NeighbourList::new(),
            pairs: PairTable::new(),
            terms: ParticleTerms::new(),
            wall_normal: Vec::new(),
            v_hat: vec![Vector2::zeros(); n],
            drho: vec![0.0; n],
            v_eff: vec![Vector2::zeros(); n],
            a_prev: vec![Matrix2::zeros(); n],
            stress: vec![Matrix2::zeros(); n],
            eps: vec![Matrix2::zeros(); n],
            acc: vec![Vector2::zeros(); n],
            div_t: vec![Vector2::zeros(); n],
            grad_a_prev: vec![[Matrix2::zeros(); 2]; n],
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            number_density: vec![0.0; n],
            number_density_valid: false,
            surface: vec![false; n],
            fluid_flag: vec![false; n],
            open_info: OpenBoundaryInfo::default(),
            wall_scratch: Vec::new(),
            open_candidates: Vec::new(),
            open_spawn: Vec::new(),
            open_keep: Vec::new(),
            projection: None,
            helmholtz: crate::ppe::SparseLu::default(),
            v_before: Vec::new(),
            last_helmholtz: None,
        }
    }

    /// The same solver made incompressible: the pressure from the projection (ISPH) instead of
    /// the equation of state.
    pub fn with_projection(mut self, projection: Projection) -> Self {
        self.projection = Some(projection);
        self
    }

    /// The projection (ISPH), if any.
    pub fn projection(&self) -> Option<&Projection> {
        self.projection.as_ref()
    }

    /// What the projection of the last step did (ISPH, after a step).
    pub fn last_projection(&self) -> Option<ProjectionStep> {
        self.projection.as_ref().and_then(|p| p.last)
    }

    /// Free-surface flags of the last step (all false without a free surface).
    pub fn surface(&self) -> &[bool] {
        &self.surface
    }

    /// The velocities the particles were last moved with (XSPH v̂ for fluid and buffer, zero for
    /// boundary particles) \[m/s\]: what transports mass.
    pub fn transport_velocity(&self) -> &[Vector2<f64>] {
        &self.v_hat
    }

    /// Number density of the last step (fluid and inflow particles; boundary particles only with
    /// `wall_pressure = continuity`, else zero).
    pub fn number_density(&self) -> &[f64] {
        &self.number_density
    }

    /// Open-boundary traffic of the last step.
    pub fn open_info(&self) -> OpenBoundaryInfo {
        self.open_info
    }

    /// Whether the `DA/Dt` term is solved semi-implicitly: asked for, and the law has one.
    pub fn semi_implicit(&self) -> bool {
        self.params.psi1_treatment == Psi1Treatment::SemiImplicit
            && self.law.rate_coefficient() != 0.0
    }

    /// The semi-implicit velocity solve of the last step, if any.
    pub fn last_helmholtz(&self) -> Option<crate::helmholtz::HelmholtzInfo> {
        self.last_helmholtz
    }

    /// Whether the step needs the stress pass (elastic law, or Cases 1–2, which differentiate
    /// T by (3.18)). Case 4 replaces it by the expanded-divergence pass.
    pub fn needs_stress_pass(&self) -> bool {
        (self.law.is_elastic() && self.params.case != 4)
            || self.params.case == 1
            || self.params.case == 2
    }

    /// The passes one step runs, in order (what the scene needs and nothing else).
    pub fn pipeline(&self) -> Vec<&'static str> {
        let mut p = vec!["predictor", "neighbours"];
        if self.params.free_surface.is_some() {
            p.push("free-surface");
        }
        let isph = self.projection.is_some();
        if !isph {
            p.push("pressure");
        }
        if self.params.wall_velocity != WallVelocity::Zero {
            p.push("wall-velocity");
        }
        if self.needs_stress_pass() {
            p.push("stress");
        }
        if self.params.case == 4 {
            p.push("expanded-divergence");
        }
        p.push("momentum");
        if self.semi_implicit() {
            p.push("helmholtz");
        }
        if isph {
            p.push("projection");
        }
        if self.params.open.is_some() {
            p.push("inflow-buffer");
        }
        p.extend(["continuity+xsph", "corrector"]);
        if self.params.open.is_some() {
            p.push("open-boundaries");
        }
        p
    }

    /// Elastic stress ε of the last step (zero for a Newtonian law).
    pub fn elastic_stress(&self) -> &[Matrix2<f64>] {
        &self.eps
    }

    /// Neighbour lists of the last step.
    pub fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Operator context over the current state and neighbour lists.
    pub fn ctx(&self) -> SphContext<'_, K> {
        pass_ctx!(self)
    }

    /// Velocity gradient `L_i` at particle `i` from the velocities the sums see (for observers).
    pub fn velocity_gradient_at(&self, i: usize) -> Matrix2<f64> {
        gradient_at(&self.ctx(), i, &self.v_eff)
    }

    /// Neighbour search at the current positions.
    pub fn update_neighbours(&mut self) -> Result<(), NeighbourError> {
        let radius = self.kernel.support() * self.params.h;
        self.cells.search(
            &self.particles.x,
            radius,
            &self.domain,
            &mut self.neighbours,
        )?;
        self.pairs.compute(
            self.kernel,
            self.params.h,
            &self.domain,
            &self.particles.x,
            &self.neighbours,
        );
        Ok(())
    }

    /// Advances by `dt` \[s\].
    pub fn step(&mut self, dt: f64) -> Result<(), Instability> {
        use std::time::Instant;
        let step = self.steps + 1;
        let half = 0.5 * dt;
        // 1. predictor
        let t = Instant::now();
        self.drift(half);
        self.pass_times.add("predictor", t);
        // 2. neighbours
        let t = Instant::now();
        self.update_neighbours()
            .map_err(|source| Instability::Neighbours { step, source })?;
        self.pass_times.add("neighbours", t);
        let pairs = self.neighbours.pair_count() as u64;
        let rows_pairs = |keep: &dyn Fn(Kind) -> bool| -> u64 {
            let (kind, nl) = (&self.particles.kind, &self.neighbours);
            (0..kind.len())
                .filter(|&i| keep(kind[i]))
                .map(|i| nl.of(i).len() as u64)
                .sum()
        };
        let fluid_pairs = rows_pairs(&|k| k == Kind::Fluid);
        let continuity_pairs = if self.params.wall_pressure == WallPressure::Continuity {
            pairs
        } else {
            rows_pairs(&|k| !is_boundary(k))
        };
        // 2b. free surface (number density of the previous corrector, at x^{n−½})
        if let Some(beta) = self.params.free_surface {
            let t = Instant::now();
            if !self.number_density_valid {
                let ctx = self.ctx();
                let mut n = vec![0.0; self.particles.len()];
                crate::operators::number_density(&ctx, &mut n);
                self.number_density = n;
                self.number_density_valid = true;
            }
            for (c, &k) in self.fluid_flag.iter_mut().zip(&self.particles.kind) {
                *c = k == Kind::Fluid;
            }
            crate::free_surface::detect(
                &self.number_density,
                &self.fluid_flag,
                beta,
                &mut self.surface,
            );
            self.pass_times.add("free-surface", t);
        }
        // 3. pressure (WSPH; ISPH solves for it in 7a)
        let isph = self.projection.is_some();
        if !isph {
            let t = Instant::now();
            let (c2, rho0, p0) = (
                self.params.c * self.params.c,
                self.params.rho0,
                self.params.p0,
            );
            self.particles
                .p
                .par_iter_mut()
                .zip(self.particles.rho.par_iter())
                .for_each(|(p, &rho)| *p = p0 + c2 * (rho - rho0));
            // With the mirror, free-surface particles carry p = 0 (the Dirichlet condition of
            // (4.1)).
            for (p, &s) in self.particles.p.iter_mut().zip(&self.surface) {
                if s && self.params.surface_pressure == SurfacePressure::Mirror {
                    *p = 0.0;
                }
            }
            // 3b. wall pressure from the fluid (zero normal gradient)
            if self.params.wall_pressure == WallPressure::Fluid {
                self.wall_pressure_from_fluid();
            }
            self.pass_times.add("pressure", t);
        }
        // 4. boundary velocities
        let t = Instant::now();
        self.boundary_velocities();
        if self.params.wall_velocity != WallVelocity::Zero {
            // (With zero wall velocities this is a copy, not a pass of its own.)
            self.pass_times.add("wall-velocity", t);
        }
        // 5. stresses
        if self.needs_stress_pass() {
            let t = Instant::now();
            self.stress_pass(dt);
            self.pair_visits += pairs;
            self.pass_times.add("stress", t);
        }
        if self.params.case == 4 {
            let t = Instant::now();
            self.expanded_divergence_pass(dt);
            self.pair_visits += 3 * pairs;
            self.pass_times.add("expanded-divergence", t);
        }
        // 6–7. momentum and velocity (ISPH: without the pressure gradient, giving v*)
        let t = Instant::now();
        self.momentum(!isph);
        self.pair_visits += fluid_pairs
            * match self.params.case {
                3 => 3,
                4 => 1,
                _ => 2,
            };
        let body = self.params.body_force;
        let x_max = self.params.body_force_x_max;
        let semi_implicit = self.semi_implicit();
        if semi_implicit {
            self.v_before.clone_from(&self.particles.v);
        }
        {
            let (kind, x) = (&self.particles.kind, &self.particles.x);
            let acc = &self.acc;
            self.particles
                .v
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, v)| {
                    if kind[i] == Kind::Fluid {
                        *v += acc[i] * dt;
                        if x[i].x < x_max {
                            *v += body * dt;
                        }
                    }
                });
        }
        self.pass_times.add("momentum", t);
        // 6a. Semi-implicit DA/Dt: the velocity increment from the Helmholtz solve
        if semi_implicit {
            let t = Instant::now();
            self.helmholtz_step(step)?;
            self.pass_times.add("helmholtz", t);
        }
        // 7a–b. ISPH: the projection
        if isph {
            let t = Instant::now();
            self.project(dt, step)?;
            self.pair_visits += 3 * pairs;
            self.pass_times.add("projection", t);
        }
        // 7c. inflow buffer: velocity and density from the fluid just downstream
        if let Some(open) = self.params.open {
            let t = Instant::now();
            self.inflow_buffer(&open);
            self.pass_times.add("inflow-buffer", t);
        }
        // 8. corrector
        let t = Instant::now();
        self.continuity_and_xsph();
        self.pair_visits += continuity_pairs;
        self.pass_times.add("continuity+xsph", t);
        let t = Instant::now();
        if isph {
            self.divergence_left(dt);
        }
        self.drift(half);
        self.time += dt;
        self.steps = step;
        let guard = self.guard(dt);
        self.pass_times.add("corrector", t);
        guard?;
        // 9. open boundaries: convert, insert, remove
        if let Some(open) = self.params.open {
            let t = Instant::now();
            self.open_boundaries(&open);
            self.pass_times.add("open-boundaries", t);
        }
        Ok(())
    }

    /// Sets the buffer particles' velocities and densities from the fluid just downstream (see
    /// [`OpenBoundary`] and [`InflowProfile`]).
    fn inflow_buffer(&mut self, open: &OpenBoundary) {
        let (kernel, h, domain) = (self.kernel, self.params.h, self.domain);
        let p = &mut self.particles;
        if let InflowProfile::Developed = open.profile {
            let (x0, x1) = open.slab;
            let (mut flux, mut mass, mut rho_sum, mut n) = (0.0, 0.0, 0.0, 0usize);
            for i in 0..p.len() {
                if p.kind[i] == Kind::Fluid && p.x[i].x >= x0 && p.x[i].x < x1 {
                    flux += p.mass[i] * p.v[i].x;
                    mass += p.mass[i];
                    rho_sum += p.rho[i];
                    n += 1;
                }
            }
            if n == 0 {
                return;
            }
            let (u_mean, rho) = (flux / mass, rho_sum / n as f64);
            let w = open.width;
            for i in 0..p.len() {
                if p.kind[i] == Kind::Inflow {
                    let y = p.x[i].y;
                    p.v[i] = Vector2::new(6.0 * u_mean * y * (w - y) / (w * w), 0.0);
                    p.rho[i] = rho;
                }
            }
            return;
        }
        let cells = &self.cells;
        let mut candidates = std::mem::take(&mut self.open_candidates);
        for i in 0..p.len() {
            if p.kind[i] != Kind::Inflow {
                continue;
            }
            let q = Vector2::new(open.inlet_x + open.probe_distance, p.x[i].y);
            cells.neighbours_of_point_into(&domain, q, &mut candidates);
            let near = PointNeighbourhood {
                kernel,
                h,
                domain,
                x: &p.x,
                q,
                candidates: &candidates,
            };
            let keep = |j: usize| p.kind[j] == Kind::Fluid;
            let v = near.interpolate_linear(keep, &p.v);
            let rho = near.interpolate_linear(keep, &p.rho);
            if let (Some(v), Some(rho)) = (v, rho) {
                p.v[i] = Vector2::new(v.x, 0.0);
                p.rho[i] = rho;
            }
        }
        self.open_candidates = candidates;
    }

    /// Buffer particles past the inlet become fluid, each replaced by a copy `buffer_length`
    /// upstream; particles past the outflow limit are removed. Serial and in index order, so the
    /// particle order is the same whatever the thread count.
    fn open_boundaries(&mut self, open: &OpenBoundary) {
        // The per-particle workspace arrays, listed once: edited alongside `self.particles`.
        macro_rules! for_each_workspace {
            ($m:ident) => {
                $m!(
                    v_hat,
                    drho,
                    v_eff,
                    a_prev,
                    stress,
                    eps,
                    acc,
                    div_t,
                    grad_a_prev,
                    vx,
                    vy,
                    number_density,
                    surface,
                    fluid_flag
                )
            };
        }
        let n = self.particles.len();
        let mut info = OpenBoundaryInfo::default();
        let mut spawn = std::mem::take(&mut self.open_spawn);
        spawn.clear();
        for i in 0..n {
            if self.particles.kind[i] == Kind::Inflow && self.particles.x[i].x >= open.inlet_x {
                self.particles.kind[i] = Kind::Fluid;
                spawn.push(i);
                info.converted += 1;
            }
        }
        for &i in &spawn {
            let mut x = self.particles.x[i];
            x.x -= open.buffer_length;
            self.particles.push_copy(i, x);
            *self.particles.kind.last_mut().expect("just pushed") = Kind::Inflow;
            macro_rules! copy {
                ($($f:ident),*) => { $( let v = self.$f[i].clone(); self.$f.push(v); )* };
            }
            for_each_workspace!(copy);
        }
        self.open_spawn = spawn;
        let mut keep = std::mem::take(&mut self.open_keep);
        keep.clear();
        keep.extend((0..self.particles.len()).map(|i| {
            let k = self.particles.kind[i];
            !((k == Kind::Fluid || k == Kind::Inflow) && self.particles.x[i].x > open.outlet_x)
        }));
        info.removed = keep.iter().filter(|&&k| !k).count();
        if info.removed > 0 {
            self.particles.retain(&keep);
            macro_rules! filter {
                ($($f:ident),*) => { $( { let mut k = keep.iter(); self.$f.retain(|_| *k.next().expect("flag")); } )* };
            }
            for_each_workspace!(filter);
        }
        self.open_keep = keep;
        self.open_info = info;
    }

    /// Half drift: fluid positions with v̂, all densities with k.
    fn drift(&mut self, half: f64) {
        let domain = self.domain;
        let p = &mut self.particles;
        let (kind, v_hat, drho) = (&p.kind, &self.v_hat, &self.drho);
        p.x.par_iter_mut().enumerate().for_each(|(i, x)| {
            if kind[i] == Kind::Fluid || kind[i] == Kind::Inflow {
                *x += v_hat[i] * half;
                domain.wrap(x);
            }
        });
        p.rho
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, r)| *r += drho[i] * half);
    }

    /// `p_b = max(p0, Σ_f p_f W_bf / Σ_f W_bf)` over the moving neighbours of each wall or dummy
    /// particle (`p0` where there are none) and `ρ_b = ρ0 + (p_b − p0)/c²`. The floor at `p0`
    /// keeps a wall from pulling fluid in: without it, fluid under tension near the die inlet
    /// (acoustic noise of ±50 kPa about p ≈ 0) was drawn into the dummy layers within 20 ms.
    fn wall_pressure_from_fluid(&mut self) {
        let ctx = pass_ctx!(self);
        let kind = &self.particles.kind;
        let p = &self.particles.p;
        let p0 = self.params.p0;
        let moving = |j: usize| kind[j] == Kind::Fluid || kind[j] == Kind::Inflow;
        let mut p_wall = std::mem::take(&mut self.wall_scratch);
        p_wall.resize(kind.len(), 0.0);
        for_each_particle(&mut p_wall, |i| {
            if is_boundary(kind[i]) {
                crate::operators::shepard_at(&ctx, i, moving, p)
                    .unwrap_or(p0)
                    .max(p0)
            } else {
                p[i]
            }
        });
        let (c2, rho0) = (self.params.c * self.params.c, self.params.rho0);
        for (i, &p_b) in p_wall.iter().enumerate() {
            if is_boundary(self.particles.kind[i]) {
                self.particles.p[i] = p_b;
                self.particles.rho[i] = rho0 + (p_b - p0) / c2;
            }
        }
        self.wall_scratch = p_wall;
    }

    fn boundary_velocities(&mut self) {
        let (kind, v, x, mirror) = (
            &self.particles.kind,
            &self.particles.v,
            &self.particles.x,
            &self.particles.mirror,
        );
        let mode = self.params.wall_velocity;
        // The fits use the moving particles only: querying their own cells returns the kept
        // subsequence of the full query, in the same order, so the fits are the same.
        let moving = |j: usize| kind[j] == Kind::Fluid || kind[j] == Kind::Inflow;
        if mode != WallVelocity::Zero {
            self.moving_cells.build_subset_of(&self.cells, moving);
        }
        let (kernel, h, domain, cells) =
            (self.kernel, self.params.h, self.domain, &self.moving_cells);
        for_each_particle(&mut self.v_eff, |i| {
            if kind[i] == Kind::Fluid || kind[i] == Kind::Inflow || mode == WallVelocity::Zero {
                return v[i];
            }
            let q = mirror[i];
            SCRATCH.with(|buf| {
                let mut candidates = buf.borrow_mut();
                cells.neighbours_of_point_into(&domain, q, &mut candidates);
                let near = PointNeighbourhood {
                    kernel,
                    h,
                    domain,
                    x,
                    q,
                    candidates: &candidates,
                };
                let ghost = if mode == WallVelocity::Mirror {
                    // v_b = −v(q_b), v interpolated (linear MLS) from the fluid at the reflection
                    // q_b of the boundary particle across its wall.
                    near.interpolate_linear(moving, v).map(|vq| -vq)
                } else {
                    // The no-slip quadratic fit around q_b, evaluated at the boundary particle.
                    let half = (q - x[i]) * 0.5;
                    let d = half.norm();
                    near.extrapolate_no_slip(x[i] + half, half / d, moving, v, -d)
                };
                ghost.unwrap_or_else(Vector2::zeros)
            })
        });
    }

    /// The semi-implicit `DA/Dt` step ([`crate::helmholtz`]): the explicit increments
    /// `Δv* = v − v_before` of the fluid become `Δv` of `(ρ_i − c∇²)Δv = ρ_i Δv*`.
    fn helmholtz_step(&mut self, step: usize) -> Result<(), Instability> {
        let ctx = pass_ctx!(self);
        let c = self.law.rate_coefficient();
        let sys = crate::helmholtz::assemble(&ctx, &self.particles.kind, c);
        let mut dv: Vec<Vector2<f64>> = self
            .particles
            .v
            .iter()
            .zip(&self.v_before)
            .map(|(v, v0)| v - v0)
            .collect();
        let rho = &self.particles.rho;
        let unknowns = sys.a.n;
        let info =
            crate::helmholtz::solve(sys, rho, &mut dv, &mut self.helmholtz).map_err(|source| {
                Instability::Helmholtz {
                    step,
                    time: self.time,
                    unknowns,
                    source,
                }
            })?;
        // The unknowns are the fluid particles (`helmholtz::assemble`).
        let kind = &self.particles.kind;
        for (i, v) in self.particles.v.iter_mut().enumerate() {
            if kind[i] == Kind::Fluid {
                *v = self.v_before[i] + dv[i];
            }
        }
        self.last_helmholtz = Some(info);
        Ok(())
    }

    fn stress_pass(&mut self, dt: f64) {
        let ctx = pass_ctx!(self);
        let (law, rate, case, v_eff, p) = (
            self.law,
            self.rate,
            self.params.case,
            &self.v_eff,
            &self.particles.p,
        );
        let traceless = self.params.deviatoric_gradient;
        // Semi-implicit: the linear `c DA/Dt` is the velocity solve's, not the stress's.
        let lagged = self.params.psi1_treatment == Psi1Treatment::Lagged;
        let mu = law.viscosity();
        self.stress
            .par_iter_mut()
            .zip(self.eps.par_iter_mut())
            .zip(self.a_prev.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((s, e), a_prev))| {
                let l = deviatoric_if(traceless, gradient_at(&ctx, i, v_eff));
                let a = l + l.transpose();
                let eps = if law.is_elastic() {
                    let da_dt = if lagged {
                        rate.rate(&a, a_prev, dt)
                    } else {
                        Matrix2::zeros()
                    };
                    law.elastic_stress(&l, &da_dt)
                } else {
                    Matrix2::zeros()
                };
                *a_prev = a;
                *e = eps;
                *s = match case {
                    1 => eps + a * mu - Matrix2::identity() * p[i],
                    2 => eps + a * mu,
                    _ => eps,
                };
            });
    }

    /// Case 4 (thesis §4.4.2, the expanded (4.8)/(4.9)): `∇·T` in a single loop at each fluid
    /// particle from `L` (3.16) and the Hessians of `v_x`, `v_y` (3.36), by the chain rule:
    /// `(∇·T)_a = Σ_j ∂_j T_aj` with `∂_j T = T'(L, R)[∂_j L, ∂_j R]`, where `(∂_j L)_ab = ∂_j∂_b v_a`
    /// and `∂_j R` is the rate scheme applied to `∂_j A`. Every law here is at most quadratic in
    /// `(L, R)`, so the directional derivative is exactly the central difference
    /// `(T(L + G, R + S) − T(L − G, R − S))/2`, for any law and form.
    fn expanded_divergence_pass(&mut self, dt: f64) {
        for (i, v) in self.v_eff.iter().enumerate() {
            self.vx[i] = v.x;
            self.vy[i] = v.y;
        }
        let ctx = pass_ctx!(self);
        let (law, rate, kind, v_eff, vx, vy) = (
            self.law,
            self.rate,
            &self.particles.kind,
            &self.v_eff,
            &self.vx,
            &self.vy,
        );
        let traceless = self.params.deviatoric_gradient;
        let mu = law.viscosity();
        let dev = |m| deviatoric_if(traceless, m);
        self.div_t
            .par_iter_mut()
            .zip(self.eps.par_iter_mut())
            .zip(self.a_prev.par_iter_mut())
            .zip(self.grad_a_prev.par_iter_mut())
            .enumerate()
            .for_each(|(i, (((d, e), a_prev), ga_prev))| {
                if kind[i] != Kind::Fluid {
                    *d = Vector2::zeros();
                    return;
                }
                let l = dev(gradient_at(&ctx, i, v_eff));
                let a = l + l.transpose();
                let r = rate.rate(&a, a_prev, dt);
                let (hx, hy) = (
                    second_derivative_at(&ctx, i, vx),
                    second_derivative_at(&ctx, i, vy),
                );
                let mut div = Vector2::zeros();
                for j in 0..2 {
                    let g = dev(Matrix2::new(hx[(j, 0)], hx[(j, 1)], hy[(j, 0)], hy[(j, 1)]));
                    let ga = g + g.transpose();
                    let sr = rate.rate(&ga, &ga_prev[j], dt);
                    let dt_j = (law.extra_stress(&(l + g), &(r + sr))
                        - law.extra_stress(&(l - g), &(r - sr)))
                        * 0.5;
                    div += dt_j.column(j);
                    ga_prev[j] = ga;
                }
                *d = div;
                *e = law.extra_stress(&l, &r) - a * mu;
                *a_prev = a;
            });
    }

    fn pressure_gradient(&self) -> PressureGradientRule {
        // ISPH: always the difference form (3.16), the thesis's Case 3 gradient. The product
        // form adds `p_i Σ V_j ∇W`, which does not vanish where the support is truncated; with
        // the projection's pressures it blew a die apart at the exit within 13 steps (measured).
        PressureGradientRule {
            symmetric: self.params.pressure_gradient == PressureGradient::Symmetric
                && self.projection.is_none(),
            mirror: self.params.surface_pressure == SurfacePressure::Mirror
                || self.projection.is_some(),
        }
    }

    /// ISPH steps 7a–b: `∇·v*` over the moving particles (3.17), the PPE assembled (walls:
    /// `∂p/∂n = ρ v*·n/Δt`) and solved (warm start: the last pressure), `v^{n+1} = v* − (Δt/ρ0)∇p`
    /// on fluid particles.
    fn project(&mut self, dt: f64, step: usize) -> Result<(), Instability> {
        let mut proj = self
            .projection
            .take()
            .expect("ISPH step without a projection");
        let p = &self.particles;
        proj.normal.clear();
        proj.normal.extend((0..p.len()).map(|i| match p.kind[i] {
            Kind::Wall | Kind::Dummy => (p.mirror[i] - p.x[i]).normalize(),
            Kind::Inflow | Kind::Fluid => Vector2::zeros(),
        }));
        // ∇·v* of the fluid among the moving particles only: the boundary particles' share, the
        // normal flux through the wall, is the wall rows' Neumann data. (Counting it here too,
        // with the Neumann term on the acceleration f* instead of v*, removed a wall-normal
        // push twice and never a wall-normal velocity: in a fluid at rest under gravity the
        // corrected velocity settled at 0.96 g Δt away from the wall, measured.)
        {
            let ctx = pass_ctx!(self);
            let (kind, v) = (&self.particles.kind, &self.particles.v);
            let moving = |j: usize| kind[j] == Kind::Fluid || kind[j] == Kind::Inflow;
            proj.div.resize(kind.len(), 0.0);
            for_each_particle(&mut proj.div, |i| {
                if kind[i] == Kind::Fluid {
                    crate::operators::divergence_over_at(&ctx, i, moving, v)
                } else {
                    0.0
                }
            });
        }
        let (assemble_seconds, solve_seconds);
        let solved = {
            let ctx = self.ctx();
            let input = crate::ppe::PpeInput {
                kind: &self.particles.kind,
                surface: &self.surface,
                div: &proj.div,
                v_star: &self.particles.v,
                normal: &proj.normal,
                dt,
                rho0: self.params.rho0,
                volume_tolerance: proj.volume_tolerance,
            };
            let clock = std::time::Instant::now();
            crate::ppe::assemble(&ctx, &input, &mut proj.sys);
            assemble_seconds = clock.elapsed().as_secs_f64();
            let p = &self.particles.p;
            proj.rows.clear();
            proj.rows.extend(proj.sys.particle_of.iter().map(|&i| p[i]));
            let clock = std::time::Instant::now();
            let solved = proj.solver.solve(&proj.sys, &mut proj.rows);
            solve_seconds = clock.elapsed().as_secs_f64();
            solved
        };
        let info = match solved {
            Ok(info) => info,
            Err(source) => {
                let unknowns = proj.sys.info.unknowns;
                self.projection = Some(proj);
                return Err(Instability::Pressure {
                    step,
                    time: self.time,
                    unknowns,
                    source,
                });
            }
        };
        self.particles.p.iter_mut().for_each(|p| *p = 0.0);
        for (r, &i) in proj.sys.particle_of.iter().enumerate() {
            self.particles.p[i] = proj.rows[r];
        }
        proj.last = Some(ProjectionStep {
            ppe: proj.sys.info,
            solve: info,
            assemble_seconds,
            solve_seconds,
            ..Default::default()
        });
        self.projection = Some(proj);
        // v^{n+1} = v* − (Δt/ρ)∇p
        let gradient = self.pressure_gradient();
        let ctx = pass_ctx!(self);
        let (kind, p, rho, surface) = (
            &self.particles.kind,
            &self.particles.p,
            &self.particles.rho,
            &self.surface,
        );
        for_each_particle(&mut self.acc, |i| {
            if kind[i] == Kind::Fluid {
                -gradient.at(&ctx, i, p, surface) / rho[i]
            } else {
                Vector2::zeros()
            }
        });
        for (v, (a, k)) in self
            .particles
            .v
            .iter_mut()
            .zip(self.acc.iter().zip(&self.particles.kind))
        {
            if *k == Kind::Fluid {
                *v += a * dt;
            }
        }
        Ok(())
    }

    /// ISPH, after the corrector's continuity sum: records `max |∇·v^{n+1}| Δt` and the number
    /// density drift, then discards the density rate (ρ stays ρ0).
    fn divergence_left(&mut self, dt: f64) {
        let (kind, surface, rho) = (&self.particles.kind, &self.surface, &self.particles.rho);
        let nd = &self.number_density;
        let mut div_dt: f64 = 0.0;
        for i in 0..kind.len() {
            if kind[i] == Kind::Fluid && !surface[i] {
                div_dt = div_dt.max((self.drho[i] / rho[i]).abs() * dt);
            }
        }
        let Some(proj) = self.projection.as_mut() else {
            return;
        };
        let n0 = *proj.n0.get_or_insert_with(|| {
            (0..kind.len())
                .filter(|&i| kind[i] == Kind::Fluid)
                .map(|i| nd[i])
                .fold(0.0, f64::max)
        });
        let mut drift: f64 = 0.0;
        for i in 0..kind.len() {
            if kind[i] == Kind::Fluid
                && !surface[i]
                && !self.neighbours.of(i).iter().any(|&j| surface[j as usize])
            {
                drift = drift.max((nd[i] / n0 - 1.0).abs());
            }
        }
        if let Some(last) = proj.last.as_mut() {
            last.max_divergence_dt = div_dt;
            last.max_number_density_drift = drift;
        }
        self.drho.iter_mut().for_each(|k| *k = 0.0);
    }

    /// Accelerations of the fluid from the stress divergence, with or without the pressure
    /// gradient ([`Self::pressure_gradient_at`]).
    fn momentum(&mut self, with_pressure: bool) {
        let pp = &self.particles;
        self.terms.compute(&pp.mass, &pp.rho, &pp.p);
        let ctx = pass_ctx!(self).with_terms(&self.terms);
        let (kind, p, rho, v_eff, stress, div_t, surface) = (
            &self.particles.kind,
            &self.particles.p,
            &self.particles.rho,
            &self.v_eff,
            &self.stress,
            &self.div_t,
            &self.surface,
        );
        let mu = self.law.viscosity();
        let case = self.params.case;
        let with_stress = self.needs_stress_pass();
        let gradient = self.pressure_gradient();
        for_each_particle(&mut self.acc, |i| {
            if kind[i] != Kind::Fluid {
                return Vector2::zeros();
            }
            if case == 3 {
                // `div − ∇p/ρ + (μ/ρ)∇²v` with the three sums in one loop (the same numbers as
                // `div_over_rho_at`, `self.pressure_gradient().at` and `laplacian_at`).
                let (div, g, lap) = momentum_sums_at(
                    &ctx,
                    i,
                    with_stress.then_some(stress.as_slice()),
                    p,
                    gradient.symmetric,
                    v_eff,
                );
                let grad_p = if !with_pressure {
                    Vector2::zeros()
                } else if gradient.mirror && surface[i] {
                    mirror_pressure_gradient_at(&ctx, i, p)
                } else if gradient.symmetric {
                    g * ctx.rho[i]
                } else {
                    g
                };
                return div - grad_p / rho[i] + lap * (mu / rho[i]);
            }
            let div = if with_stress {
                div_over_rho_at(&ctx, i, stress)
            } else {
                Vector2::zeros()
            };
            let grad_p = |i| {
                if with_pressure {
                    gradient.at(&ctx, i, p, surface)
                } else {
                    Vector2::zeros()
                }
            };
            match case {
                1 => div,
                2 => div - grad_p(i) / rho[i],
                // Case 4 (Case 3 returned above).
                _ => (div_t[i] - grad_p(i)) / rho[i],
            }
        });
    }

    fn continuity_and_xsph(&mut self) {
        let pp = &self.particles;
        self.terms.compute(&pp.mass, &pp.rho, &pp.p);
        self.wall_normal.clear();
        self.wall_normal.extend((0..pp.len()).map(|b| {
            if is_boundary(pp.kind[b]) {
                (pp.mirror[b] - pp.x[b]).normalize()
            } else {
                Vector2::zeros()
            }
        }));
        let ctx = pass_ctx!(self).with_terms(&self.terms);
        let (kind, v, wall_normal) = (&self.particles.kind, &self.particles.v, &self.wall_normal);
        let eps_x = self.params.xsph_epsilon;
        let continuity_walls = self.params.wall_pressure == WallPressure::Continuity;
        let w0 = self.kernel.w(0.0, self.params.h);
        self.drho
            .par_iter_mut()
            .zip(self.v_hat.par_iter_mut())
            .zip(self.number_density.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((k, vh), nd))| {
                if is_boundary(kind[i]) && !continuity_walls {
                    // Nothing of a boundary particle is evolved here: its pressure comes from
                    // the fluid, it does not move, and no pass reads its number density.
                    (*k, *vh, *nd) = (0.0, Vector2::zeros(), 0.0);
                    return;
                }
                let v_i = v[i];
                let (mut div, mut smooth, mut wsum) = (0.0, Vector2::zeros(), w0);
                ctx.for_pairs_fw(i, |j, x_ij, f_ij, w| {
                    let v_ij = v_i - v[j];
                    let grad_w_ij = x_ij * f_ij;
                    let (b_i, b_j) = (is_boundary(kind[i]), is_boundary(kind[j]));
                    let v_div = if b_i != b_j {
                        // Between a boundary particle and a moving one only the wall-normal part
                        // of the relative velocity counts: sliding along a wall at rest (and past
                        // its end, at a die exit) neither compresses nor expands either of them.
                        let n = wall_normal[if b_i { i } else { j }];
                        n * v_ij.dot(&n)
                    } else {
                        v_ij
                    };
                    div += ctx.volume(j) * v_div.dot(&grad_w_ij);
                    smooth += v_ij * w;
                    wsum += w;
                });
                *nd = wsum;
                (*k, *vh) = match kind[i] {
                    Kind::Fluid => (ctx.rho[i] * div, v_i - smooth * (eps_x / wsum)),
                    // The buffer's density is set from the fluid downstream; it moves with the
                    // same XSPH velocity as fluid would, so that a row keeps its spacing as it
                    // crosses the inlet (with v instead, the rows were compressed by v/v̂ there:
                    // up to 20 % at h = 0.32 H, where XSPH slows the core markedly).
                    // Rows stay at their y.
                    Kind::Inflow => (0.0, Vector2::new(v_i.x - smooth.x * (eps_x / wsum), 0.0)),
                    Kind::Wall | Kind::Dummy => (ctx.rho[i] * div, Vector2::zeros()),
                };
            });
        self.number_density_valid = true;
    }

    /// The box a fluid particle must stay in (`lo`, `hi`) \[m\]; one outside it has escaped
    /// (the run guard stops the run). It is the bounding box of the initial particles (fluid and
    /// walls) widened on every side by half its larger side: for the die half the die's length
    /// beside it, for the Poiseuille channel half its width beyond each wall. Far beyond anything a
    /// sound flow does (the jet swells by tens of per cent of the die height), near enough to
    /// stop the run before the neighbour search is asked for millions of empty cells.
    pub fn escape_box(&self) -> (Vector2<f64>, Vector2<f64>) {
        self.escape_box
    }

    /// The state that carries over between steps (see [`SolverState`]).
    pub fn state(&self) -> SolverState {
        SolverState {
            particles: self.particles.clone(),
            time: self.time,
            steps: self.steps,
            pair_visits: self.pair_visits,
            max_density_deviation_seen: self.max_density_deviation_seen,
            escape_box: self.escape_box,
            body_force: self.params.body_force,
            v_hat: self.v_hat.clone(),
            drho: self.drho.clone(),
            v_eff: self.v_eff.clone(),
            a_prev: self.a_prev.clone(),
            stress: self.stress.clone(),
            eps: self.eps.clone(),
            acc: self.acc.clone(),
            div_t: self.div_t.clone(),
            grad_a_prev: self.grad_a_prev.clone(),
            number_density: self.number_density.clone(),
            number_density_valid: self.number_density_valid,
            surface: self.surface.clone(),
            open_info: self.open_info,
            n0: self.projection.as_ref().and_then(|p| p.n0),
        }
    }

    /// Continues from `state` (of a solver built from the same scene): afterwards every step is
    /// the one the solver that wrote the state would have taken. Checks the array lengths and the
    /// solver kind; the solver is unchanged on an error.
    pub fn restore(&mut self, state: SolverState) -> Result<(), StateError> {
        let n = state.particles.len();
        let lengths: [(&'static str, usize); 18] = [
            ("particles.x", state.particles.x.len()),
            ("particles.v", state.particles.v.len()),
            ("particles.rho", state.particles.rho.len()),
            ("particles.mass", state.particles.mass.len()),
            ("particles.p", state.particles.p.len()),
            ("particles.kind", state.particles.kind.len()),
            ("particles.mirror", state.particles.mirror.len()),
            ("v_hat", state.v_hat.len()),
            ("drho", state.drho.len()),
            ("v_eff", state.v_eff.len()),
            ("a_prev", state.a_prev.len()),
            ("stress", state.stress.len()),
            ("eps", state.eps.len()),
            ("acc", state.acc.len()),
            ("div_t", state.div_t.len()),
            ("grad_a_prev", state.grad_a_prev.len()),
            ("number_density", state.number_density.len()),
            ("surface", state.surface.len()),
        ];
        for (field, len) in lengths {
            if len != n {
                return Err(StateError::Length {
                    field,
                    len,
                    particles: n,
                });
            }
        }
        let kind = |isph: bool| if isph { "ISPH" } else { "WSPH" };
        let isph = self.projection.is_some();
        if state.n0.is_some() && !isph {
            return Err(StateError::Solver {
                state: kind(true),
                solver: kind(isph),
            });
        }
        self.particles = state.particles;
        self.time = state.time;
        self.steps = state.steps;
        self.pair_visits = state.pair_visits;
        self.max_density_deviation_seen = state.max_density_deviation_seen;
        self.escape_box = state.escape_box;
        self.params.body_force = state.body_force;
        self.v_hat = state.v_hat;
        self.drho = state.drho;
        self.v_eff = state.v_eff;
        self.a_prev = state.a_prev;
        self.stress = state.stress;
        self.eps = state.eps;
        self.acc = state.acc;
        self.div_t = state.div_t;
        self.grad_a_prev = state.grad_a_prev;
        self.number_density = state.number_density;
        self.number_density_valid = state.number_density_valid;
        self.surface = state.surface;
        self.open_info = state.open_info;
        // Per-particle scratch kept in step with the particles by the open boundaries; each
        // pass writes it before reading it.
        self.vx.resize(n, 0.0);
        self.vy.resize(n, 0.0);
        self.fluid_flag.resize(n, false);
        if let Some(p) = self.projection.as_mut() {
            p.n0 = state.n0;
        }
        Ok(())
    }

    /// The run guard, after each step of `dt` \[s\]: every velocity and position finite, every
    /// fluid particle inside [`escape_box`](Self::escape_box), the density (WSPH) or number
    /// density (ISPH) within `max_density_deviation`, and the Courant number of the fixed step at
    /// the fastest fluid particle, `Δt (c + |v|max)/h` (ISPH: `Δt |v|max/h`), at most 1: beyond
    /// it the step the flow now needs has fallen below the one in use, and a particle crosses
    /// more than a smoothing length per step (the scene's step is derived with CFL numbers of
    /// 0.125 and 0.175 at the reference speed, so a sound run stays far below 1).
    fn guard(&mut self, dt: f64) -> Result<(), Instability> {
        let n0 = self.projection.as_ref().and_then(|p| p.n0);
        let p = &self.particles;
        let mut fluid_max: f64 = 0.0;
        let (mut v_max, mut fastest) = (0.0f64, None);
        let (lo, hi) = self.escape_box;
        let bad = |particle: usize, field, value, why| Instability::Field {
            step: self.steps,
            time: self.time,
            particle,
            kind: p.kind[particle],
            x: p.x[particle].x,
            y: p.x[particle].y,
            field,
            value,
            why,
        };
        for i in 0..p.len() {
            if !(p.v[i].x.is_finite() && p.v[i].y.is_finite()) {
                return Err(bad(i, "velocity", p.v[i].norm(), "not finite"));
            }
            if !(p.x[i].x.is_finite() && p.x[i].y.is_finite()) {
                return Err(bad(i, "position", p.x[i].norm(), "not finite"));
            }
            if p.kind[i] == Kind::Fluid {
                let x = p.x[i];
                if x.x < lo.x || x.x > hi.x || x.y < lo.y || x.y > hi.y {
                    let out = (lo.x - x.x).max(x.x - hi.x).max(lo.y - x.y).max(x.y - hi.y);
                    return Err(bad(
                        i,
                        "distance outside the escape box",
                        out,
                        "a fluid particle left the domain",
                    ));
                }
                let speed = p.v[i].norm();
                if speed > v_max {
                    (v_max, fastest) = (speed, Some(i));
                }
            }
            if let Some(n0) = n0 {
                // ISPH: ρ = ρ0; the number density off the free surface: compression anywhere,
                // expansion only where the support is full (a particle about to leave the
                // surface, e.g. at the jet's front, thins out without anything going wrong).
                let dev = self.number_density[i] / n0 - 1.0;
                let limit = self.params.max_density_deviation;
                let full = || {
                    !self
                        .neighbours
                        .of(i)
                        .iter()
                        .any(|&j| self.surface[j as usize])
                };
                if p.kind[i] == Kind::Fluid
                    && !self.surface[i]
                    && (dev.is_nan() || dev > limit || (dev < -limit && full()))
                {
                    return Err(bad(
                        i,
                        "number density",
                        self.number_density[i],
                        "|n/n0 − 1| beyond solver.max_density_deviation",
                    ));
                }
                continue;
            }
            let dev = (p.rho[i] - self.params.rho0).abs() / self.params.rho0;
            if p.kind[i] == Kind::Fluid {
                fluid_max = fluid_max.max(dev);
            }
            if dev.is_nan() || dev > self.params.max_density_deviation {
                return Err(bad(
                    i,
                    "density",
                    p.rho[i],
                    "density deviation beyond solver.max_density_deviation",
                ));
            }
        }
        if let Some(i) = fastest {
            let c = if n0.is_some() { 0.0 } else { self.params.c };
            let courant = dt * (c + v_max) / self.params.h;
            if courant > 1.0 {
                return Err(bad(
                    i,
                    "Courant number",
                    courant,
                    "the fixed step exceeds the CFL bound at this particle's speed",
                ));
            }
        }
        if let Some(last) = self.last_projection() {
            fluid_max = last.max_number_density_drift;
        }
        self.max_density_deviation_seen = self.max_density_deviation_seen.max(fluid_max);
        Ok(())
    }

    /// Largest |ρ − ρ0|/ρ0 over fluid particles at the end of any step so far (tracked by the
    /// run guard, which scans every particle anyway); ISPH: the largest number-density drift
    /// [`ProjectionStep::max_number_density_drift`].
    pub fn max_density_deviation_seen(&self) -> f64 {
        self.max_density_deviation_seen
    }
}
