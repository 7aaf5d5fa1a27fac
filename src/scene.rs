//! Scenes: the complete, documented parameter set of a run, read from TOML.
//!
//! A scene file names only what differs from the defaults; every field has a default, a unit
//! and a meaning (below). Unknown keys are errors. `--set KEY=VALUE` overrides any key of the
//! resolved scene (the VALUE is read as a TOML value; a bare word is taken as a string), and a
//! key that does not exist is an error. [`Scene::validate`] checks every value before anything
//! is allocated and names the key, the value and what is allowed.

use crate::fluid::Form;
use crate::kernel::KernelChoice;
use serde::{Deserialize, Serialize};

/// A problem with a scene: always names the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// The text is not valid TOML or does not match the scene schema (unknown key, wrong type).
    #[error("scene {origin}: {message}")]
    Parse {
        /// Where the text came from (file or built-in name).
        origin: String,
        /// The parser's message, which names the key and its position.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("invalid scene: `{key}` = {value}: {allowed}")]
    Invalid {
        /// Dotted key, e.g. `fluid.density`.
        key: String,
        /// The offending value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// `--set` on a key the scene does not have, or a malformed `--set`.
    #[error("--set {arg}: {message}")]
    Set {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
    /// A scene name that is neither a file nor a built-in.
    #[error("no scene file or built-in scene named `{0}` (built-ins: {1})")]
    NotFound(String, String),
}

/// Shape of the flow domain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GeometryKind {
    /// Plane channel between walls at y = 0 and y = `width`, periodic in x with period `length`.
    #[default]
    Channel,
    /// Slit die between walls at y = 0 and y = `width` for 0 ≤ x ≤ `length` (exit at
    /// x = `length`), fed at x = 0 by an inflow buffer, free extrudate beyond the exit; particles
    /// past x = `length + outflow_length` are removed.
    DieSwell,
    /// The benchmark die: a slit die of width H = `width` and length `die_length` · H on an
    /// isotropic lattice (dx = dy = H/`resolution.ny`), fed at its inlet with the fully developed
    /// profile at `forcing.mean_velocity`, then a free extrudate over `extrudate_length` · H
    /// past which particles leave. The swell is measured over the far-field plateau
    /// `observers.plateau`. No gravity, no surface tension.
    DieSwellBenchmark,
}

/// `[geometry]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Geometry {
    /// Domain shape. Default `"channel"`.
    pub kind: GeometryKind,
    /// Channel (die) width H \[m\]: the walls are at y = 0 and y = width. Default 0.01.
    pub width: f64,
    /// Channel length L \[m\], the period in x; for a die, the die length (exit at x = L).
    /// Default 0.2.
    pub length: f64,
    /// Die only: distance past the exit at which particles leave the domain \[m\]; must lie
    /// beyond the last swell station by at least one kernel radius. Default 0.07.
    pub outflow_length: f64,
    /// Benchmark die only: the die length in units of H \[–\] (the die is `die_length` · `width`
    /// long; `die_length` · `resolution.ny` must be a whole number). Default 5.
    pub die_length: f64,
    /// Benchmark die only: the free extrudate's length past the exit in units of H \[–\];
    /// particles leave beyond it. Default 10.
    pub extrudate_length: f64,
}

impl Default for Geometry {
    fn default() -> Self {
        Geometry {
            kind: GeometryKind::Channel,
            width: 0.01,
            length: 0.2,
            outflow_length: 0.07,
            die_length: 5.0,
            extrudate_length: 10.0,
        }
    }
}

/// Rheological model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// `T = μA`.
    Newtonian,
    /// Second-order fluid in the form `fluid.form`.
    #[default]
    SecondOrder,
}

/// `[fluid]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fluid {
    /// Reference density ρ0 \[kg/m³\]. Default 1000.
    pub density: f64,
    /// Shear viscosity μ \[Pa s\]. Default 10.
    pub viscosity: f64,
    /// `"newtonian"` or `"second-order"`. Default `"second-order"`.
    pub model: Model,
    /// First normal-stress coefficient Ψ1 \[Pa s²\], thesis sign convention (negative swells with
    /// form Ab; the standard coefficient is −2Ψ1). Ignored by the Newtonian model. Default −2e-3.
    pub psi1: f64,
    /// Signed ratio Ψ2/Ψ1 \[–\]. Default 0.1 (Ψ2 has the sign of Ψ1: N2/N1 = −0.05 with Ab).
    pub psi2_ratio: f64,
    /// Constitutive form `"Aa"` … `"Bd"` (family A Rivlin–Ericksen / B CEF; derivative a
    /// covariant, b contravariant, c mixed, d Jaumann). Default `"Ab"`.
    pub form: Form,
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: 1000.0,
            viscosity: 10.0,
            model: Model::SecondOrder,
            psi1: -2e-3,
            psi2_ratio: 0.1,
            form: Form::Ab,
        }
    }
}

/// `[forcing]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Forcing {
    /// Body force per unit mass along +x \[N/kg = m/s²\], on fluid particles (die: inside the die
    /// only). With `target_velocity`, the controller's starting value (0: the Poiseuille estimate
    /// 1.02 · 8μv/(ρH²)). Default 3200.
    pub body_force: f64,
    /// Die only: target centreline velocity at the profile station \[m/s\]; 0: off (the body
    /// force is fixed). When on, a PI controller adjusts the force during start-up until the
    /// extrudate has reached the outflow limit and the measured centreline velocity (filtered
    /// over one viscous time τ = H²/(π²ν)) has stayed within `controller_tolerance` of the target
    /// for τ, then holds the force fixed. Default 0.
    pub target_velocity: f64,
    /// Controller gain K \[–\]: F = F0 (1 + K (e + ∫e dt/τ)), e = 1 − v/v_target,
    /// τ = H²/(π²ν); the closed loop settles with time constant about τ/K. Default 3.
    pub controller_gain: f64,
    /// Controller lock tolerance on |1 − v/v_target| \[–\]. Default 0.01.
    pub controller_tolerance: f64,
    /// Benchmark die only: the die's mean velocity U \[m/s\] (> 0). The inflow buffer carries the
    /// fully developed profile 6U y(H − y)/H², and the body force inside the die is the one that
    /// drives that flow, 12 η U/(ρ H²) (η = `fluid.viscosity`), fixed. Default 0.
    pub mean_velocity: f64,
    /// Benchmark die only: the die's fluid velocity at t = 0, `"rest"` or `"developed"` (the
    /// inflow buffer's profile 6U y(H − y)/H² everywhere in the die, so that the inflow does not
    /// start by ramming fluid at rest). The steady swell does not depend on it; the start-up
    /// does (ISPH at Re ≥ 5 breaks at the inlet within 1 ms from rest, verification/STUDIES.md).
    /// Default `"rest"`.
    pub initial_velocity: InitialVelocity,
}

/// The benchmark die's initial fluid velocity (`forcing.initial_velocity`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialVelocity {
    /// At rest.
    #[default]
    Rest,
    /// The fully developed slit profile of the inflow, `6U y(H − y)/H²`.
    Developed,
}

impl Default for Forcing {
    fn default() -> Self {
        Forcing {
            body_force: 3200.0,
            target_velocity: 0.0,
            controller_gain: 3.0,
            controller_tolerance: 0.01,
            mean_velocity: 0.0,
            initial_velocity: InitialVelocity::Rest,
        }
    }
}

/// `[resolution]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Resolution {
    /// Fluid particles along x (over `geometry.length`). Default 300.
    pub nx: usize,
    /// Fluid particles across the channel (over `geometry.width`). Default 33.
    pub ny: usize,
    /// Smoothing length over the largest initial spacing, h / max(dx, dy) \[–\]. Default 1.6.
    pub h_factor: f64,
    /// Kernel: `"quintic"` (support 3h), `"cubic"` (2h) or `"wendland-c2"` (2h). Default quintic.
    pub kernel: KernelChoice,
    /// Boundary layers per wall (wall row plus dummy rows), at spacing dy. 0: the fewest whose
    /// thickness covers the kernel support. Default 0.
    pub wall_layers: usize,
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution {
            nx: 300,
            ny: 33,
            h_factor: 1.6,
            kernel: KernelChoice::Quintic,
            wall_layers: 0,
        }
    }
}

/// Which solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// Weakly compressible SPH (thesis §3.5, physics.md §5.1).
    #[default]
    Wsph,
    /// Incompressible SPH by projection (thesis §3.5, physics.md §5.2).
    Isph,
}

pub use crate::methods::{
    DensityDiffusionForm, DivergenceTime, InflowProfile, PressureGradient, ProjectionDivergence,
    Psi1Treatment, SurfacePressure, ViscousStep, ViscousTerm, WallFlux, WallPressure, WallVelocity,
};

/// Linear solver of the ISPH pressure Poisson equation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PpeMethod {
    /// BiCGSTAB with a Jacobi preconditioner ([`crate::krylov`]: parallel, the same bits for every
    /// thread count), warm-started from the last pressure (thesis).
    #[default]
    Bicgstab,
    /// faer's sparse LU, the symbolic factorisation reused while the sparsity pattern repeats.
    Lu,
}

/// Right preconditioner of the BiCGSTAB pressure solve (`solver.ppe.preconditioner`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PpePreconditioner {
    /// The diagonal of the matrix (thesis).
    #[default]
    Jacobi,
    /// One V-cycle of a Ruge–Stüben algebraic-multigrid hierarchy built from each step's matrix
    /// ([`crate::amg`]): 7–10 iterations where Jacobi takes 50–400 on the benchmark die.
    Amg,
}

impl PpePreconditioner {
    /// The preconditioner as the scene spells it.
    pub fn name(self) -> &'static str {
        match self {
            PpePreconditioner::Jacobi => "jacobi",
            PpePreconditioner::Amg => "amg",
        }
    }
}

/// Linear solver of the Helmholtz velocity step ([`crate::helmholtz`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HelmholtzMethod {
    /// faer's sparse LU, a fresh factorisation each step.
    #[default]
    Lu,
    /// BiCGSTAB of [`crate::krylov`], Jacobi-preconditioned, warm-started from the explicit
    /// increment, to relative residual 1e-10 ([`crate::helmholtz::iterative_solver`]).
    Bicgstab,
    /// The conjugate-gradient method of [`crate::krylov`] on the step's symmetric form, Jacobi-
    /// preconditioned, warm-started and stopped as BiCGSTAB is, one matrix–vector product an
    /// iteration instead of two ([`crate::helmholtz::cg_solver`]).
    Cg,
}

impl HelmholtzMethod {
    /// The method as the scene spells it.
    pub fn name(self) -> &'static str {
        match self {
            HelmholtzMethod::Lu => "lu",
            HelmholtzMethod::Bicgstab => "bicgstab",
            HelmholtzMethod::Cg => "cg",
        }
    }
}

/// `[solver.ppe]`: the pressure Poisson equation of ISPH (ignored by WSPH).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ppe {
    /// `"bicgstab"` or `"lu"`. Default `"bicgstab"`.
    pub method: PpeMethod,
    /// BiCGSTAB's right preconditioner: `"jacobi"` (the diagonal, thesis) or `"amg"` (one
    /// algebraic-multigrid V-cycle, [`crate::amg`]; with `method = "bicgstab"` only). Default
    /// `"jacobi"`.
    pub preconditioner: PpePreconditioner,
    /// BiCGSTAB: stop at relative residual ‖A p − b‖/‖b‖ below this \[–\]. Default 1e-8.
    pub tolerance: f64,
    /// BiCGSTAB: iteration limit; a solve whose warm start (the previous step's pressure)
    /// reaches it is solved again from zero, and one that reaches it from zero too stops the run
    /// as unstable. Default 1000.
    pub max_iterations: usize,
    /// BiCGSTAB: also stop once the RMS residual, as a relative volume change per step
    /// (`r Δt²`), is below this \[–\] (a divergence-free flow's right-hand side is rounding noise).
    /// Default 1e-10.
    pub volume_tolerance: f64,
    /// Relaxation coefficient α of the density-invariance source added to the right-hand side
    /// at fluid particles with full support, `α ρ0 (1 − n_i/n_0)/Δt²` (Asai et al. 2012; see
    /// [`crate::solver::Projection::with_density_invariance`]) \[–\]; 0: the divergence-free
    /// projection alone (thesis). Allowed \[0, 1\]. Default 0.
    pub density_invariance: f64,
    /// The divergence of `v*` on the right-hand side: `"difference"` (3.17 on every row, thesis)
    /// or `"quadratic-fit"` (on the rows next to the free surface, the divergence of a quadratic
    /// least-squares fit, exact for the Poiseuille parabola where the support is cut; see
    /// [`ProjectionDivergence`]). Default `"difference"`.
    pub divergence: ProjectionDivergence,
    /// Which fluid particles carry the wall rows' Neumann flux `ρ0 v*·n/Δt`: `"support"` (every
    /// fluid particle in the wall particle's support, thesis) or `"over-wall"` (only the fluid
    /// over the wall, not the extrudate past the die's exit lip; see [`WallFlux`]). Default
    /// `"support"`.
    pub wall_flux: WallFlux,
    /// The time τ over which the projection removes the divergence the flow brings into a step:
    /// `"step"` (τ = Δt, all of it each step, thesis) or `"scene-step"` (τ = the step the scene's
    /// bounds give, `isph_cfl · h/v_ref` or the viscous or body-force bound, also when `time.dt`
    /// sets a shorter one: the right-hand side `ρ0 [∇·v* − (1 − Δt/τ) ∇·vⁿ]/Δt` and the
    /// density-invariance source times Δt/τ; see [`DivergenceTime`]). Default `"step"`.
    pub divergence_time: DivergenceTime,
}

impl Default for Ppe {
    fn default() -> Self {
        Ppe {
            method: PpeMethod::Bicgstab,
            preconditioner: PpePreconditioner::Jacobi,
            tolerance: 1e-8,
            max_iterations: 1000,
            volume_tolerance: 1e-10,
            density_invariance: 0.0,
            divergence: ProjectionDivergence::Difference,
            wall_flux: WallFlux::Support,
            divergence_time: DivergenceTime::Step,
        }
    }
}

/// `[solver]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Solver {
    /// `"wsph"` or `"isph"`. Default `"wsph"`. ISPH ignores the equation-of-state keys
    /// (`delta`, `sound_speed*`, `p0`, `cfl`, `wall_pressure`, `surface_pressure`): its wall
    /// pressures are part of the pressure Poisson equation and its free surface has p = 0 with
    /// the mirror (4.1) (with `viscous_term = "full-stress"`: at the normal viscous stress).
    pub kind: SolverKind,
    /// ISPH: CFL number of `dt = isph_cfl · h/v_ref` (no sound speed) \[–\]. Default 0.175
    /// (thesis §3.5).
    pub isph_cfl: f64,
    /// ISPH: the pressure Poisson equation solver.
    pub ppe: Ppe,
    /// Stress-divergence strategy, thesis §4.4.2 Cases 1–4 (Case 3 default: ∇p by 3.16, μ∇²v by
    /// 3.37, ∇·ε by 3.18; Case 1: ∇·(−pI + T) by 3.18; Case 2: ∇p by 3.16, ∇·T by 3.18; Case 4:
    /// ∇p by 3.16, ∇·T expanded from L (3.16) and the Hessians of v (3.36) in a single loop).
    pub stress_divergence: u8,
    /// XSPH coefficient ε for particle motion \[–\]. Default 0.5.
    pub xsph_epsilon: f64,
    /// CFL number of `dt = cfl · h/(c + v_ref)`. Default 0.125.
    pub cfl: f64,
    /// Target relative density variation δ of the sound-speed rule (3.38) \[–\]. Default 0.01.
    pub delta: f64,
    /// Multiplier β on c² in (3.38) \[–\]. Default 4.
    pub sound_speed_multiplier: f64,
    /// Sound speed c \[m/s\]; 0: from (3.38) (the benchmark die without its body-force term, a
    /// force balanced by viscosity). Default 0.
    pub sound_speed: f64,
    /// Reference (maximum) velocity for c, dt, Re and De \[m/s\]; 0: the Poiseuille estimate
    /// ρFH²/(8μ). Default 0.
    pub reference_velocity: f64,
    /// Background pressure p0 of the EOS p = p0 + c²(ρ − ρ0) \[Pa\]. Default 0.
    pub p0: f64,
    /// `"extrapolate"`, `"mirror"` or `"zero"` (thesis). Default `"extrapolate"`.
    pub wall_velocity: WallVelocity,
    /// Interior pressure gradient: `"difference"` (3.16, thesis) or `"symmetric"` (product
    /// form; WSPH only, ISPH always uses 3.16). Default `"difference"`.
    pub pressure_gradient: PressureGradient,
    /// Wall and dummy pressure: `"continuity"` (thesis: their densities evolve like the fluid's)
    /// or `"fluid"` (Shepard mean of the moving neighbours' pressures). Default `"continuity"`.
    pub wall_pressure: WallPressure,
    /// Inflow buffer velocity (die): `"developed"` (the slit profile with the mean velocity of the
    /// fluid just downstream) or `"probe"` (row by row from the fluid at a probe point). Default
    /// `"developed"`.
    pub inflow: InflowProfile,
    /// Free-surface particles (die): `"mirror"` (thesis 4.1: p = 0 and the mirrored gradient) or
    /// `"eos"` (equation of state; detection for measurement only). Default `"mirror"`.
    pub surface_pressure: SurfacePressure,
    /// Run guard: stop as unstable when max |ρ − ρ0|/ρ0 exceeds this \[–\]. Default 0.2.
    pub max_density_deviation: f64,
    /// Evaluate the elastic stress from the deviatoric (traceless) velocity gradient
    /// `L − ½ tr(L) I`. The model is incompressible, so `tr L = ∇·v` is a compressibility artefact
    /// of WSPH; keeping it doubles the elastic stiffness of compression modes and halves the
    /// measured stability limit on |Ψ1| (claim C11 note). `false` is the literal thesis form.
    /// Default true.
    pub deviatoric_gradient: bool,
    /// Time treatment of the `DA/Dt` term: `"lagged"` (explicit, thesis-like) or
    /// `"semi-implicit"` (Helmholtz form, sparse LU each step; Cases 1–3). Default `"lagged"`.
    pub psi1_treatment: Psi1Treatment,
    /// Case 3's Newtonian viscous term: `"laplacian"` (μ∇²v by 3.37, thesis) or `"full-stress"`
    /// (μ∇²v plus ∇·(μLᵀ) by 3.18: the traction-free condition at a free surface; see
    /// [`ViscousTerm`]). Default `"laplacian"`.
    pub viscous_term: ViscousTerm,
    /// Case 3: time treatment of `μ∇²v`: `"explicit"` (thesis; Δt ≤ 0.125 h²/ν) or `"implicit"`
    /// (backward Euler by a sparse solve each step, no viscous bound on Δt; see [`ViscousStep`]).
    /// Default `"explicit"`.
    pub viscous_step: ViscousStep,
    /// Linear solver of the Helmholtz velocity step (`psi1_treatment = "semi-implicit"`,
    /// `viscous_step = "implicit"`): `"lu"` (faer's sparse LU, a fresh factorisation each step),
    /// `"bicgstab"` (BiCGSTAB of [`crate::krylov`], Jacobi-preconditioned, warm-started from the explicit
    /// increment, to relative residual 1e-10; [`crate::helmholtz::iterative_solver`]) or `"cg"`
    /// (conjugate gradients on the step's symmetric form, the same start and stop; positive
    /// definite where the step's coefficient is positive, as for the implicit viscous step;
    /// [`crate::helmholtz::cg_solver`]). Default `"lu"`.
    pub helmholtz_method: HelmholtzMethod,
    /// WSPH: δ of the density diffusion (δ-SPH, Molteni & Colagrossi 2009) added to the fluid's
    /// continuity equation, `δ h c ∇²ρ` over the fluid neighbours \[–\]; 0: none (thesis). Typical
    /// 0.1. ISPH ignores it. Default 0.
    pub density_diffusion: f64,
    /// WSPH: the pair term of the density diffusion: `"molteni-colagrossi"` (2009; the Laplacian
    /// of ρ) or `"antuono"` (Antuono et al. 2010: less the renormalised density gradients, zero
    /// for a linear density field also where a free surface truncates the support; see
    /// [`DensityDiffusionForm`]). No effect when `density_diffusion` is 0. Default
    /// `"molteni-colagrossi"`.
    pub density_diffusion_form: DensityDiffusionForm,
    /// Particle shifting after each step (both solvers): `A` of the shifting diffusivity
    /// `D = A h v_ref Δt` with the tensile correction and the free-surface correction of
    /// [`crate::solver::Shifting`] (Lind et al. 2012; δ+-SPH, Sun et al. 2017, uses 4) \[–\];
    /// 0: none (thesis). Default 0.
    pub shifting: f64,
    /// Steps between re-sorts of the particle storage by cell ([`crate::solver::Sph::reorder_by_cell`]):
    /// every this many steps the particles (and their per-particle state) are renumbered in the
    /// cell list's order, so that neighbours sit near each other in memory. A die's inflow
    /// appends particles and its outflow removes them, so without it the storage order drifts
    /// away from the spatial order and every pair sum reads scattered memory. The physics is
    /// unchanged; the order of the floating-point sums is not, so results move at the rounding
    /// level (and a die's by its run-to-run noise, claim C27). 0: never (the storage keeps its
    /// initial order with insertions appended). Allowed 0 ..= 1 000 000. Default 0.
    pub reorder_interval: usize,
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            kind: SolverKind::Wsph,
            isph_cfl: 0.175,
            ppe: Ppe::default(),
            stress_divergence: 3,
            xsph_epsilon: 0.5,
            cfl: 0.125,
            delta: 0.01,
            sound_speed_multiplier: 4.0,
            sound_speed: 0.0,
            reference_velocity: 0.0,
            p0: 0.0,
            wall_velocity: WallVelocity::Extrapolate,
            pressure_gradient: PressureGradient::Difference,
            wall_pressure: WallPressure::Continuity,
            surface_pressure: SurfacePressure::Mirror,
            inflow: InflowProfile::Developed,
            max_density_deviation: 0.2,
            deviatoric_gradient: true,
            psi1_treatment: Psi1Treatment::Lagged,
            viscous_term: ViscousTerm::Laplacian,
            viscous_step: ViscousStep::Explicit,
            helmholtz_method: HelmholtzMethod::Lu,
            density_diffusion: 0.0,
            density_diffusion_form: DensityDiffusionForm::MolteniColagrossi,
            shifting: 0.0,
            reorder_interval: 0,
        }
    }
}

/// `[observers]`: the die-swell measurements (ignored by channels).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Observers {
    /// Swell stations as distances past the die exit \[m\], ascending. Default
    /// [0.01, 0.03, 0.05] (thesis: x = 0.21, 0.23, 0.25 m).
    pub swell_stations: Vec<f64>,
    /// Profile station as a distance before the die exit \[m\]: centreline velocity and the
    /// profiles of `station.csv`. Default 0.015 (thesis: x = 0.185 m).
    pub profile_station: f64,
    /// Interval between samples of the swell time series \[s\]. Default 1e-4.
    pub sample_interval: f64,
    /// Steady-state window T \[s\]: the run is steady when the mean swell averaged over the last
    /// T differs from the average over the T before by less than `steady_tolerance` (after the
    /// controller has locked and the first particles have left the domain). Default 5e-3.
    pub steady_window: f64,
    /// Steady-state tolerance on the relative change of the mean swell \[–\]. Default 0.005.
    pub steady_tolerance: f64,
    /// Benchmark die only: the far-field plateau window `[a, b]` in units of H past the exit
    /// \[–\]; its swell stations are at every H/2 from a to b, and `swell_ratio.final` is the
    /// smoothed swell averaged over them. Default [4, 8].
    pub plateau: [f64; 2],
}

impl Default for Observers {
    fn default() -> Self {
        Observers {
            swell_stations: vec![0.01, 0.03, 0.05],
            profile_station: 0.015,
            sample_interval: 1e-4,
            steady_window: 5e-3,
            steady_tolerance: 0.005,
            plateau: [4.0, 8.0],
        }
    }
}

/// `[time]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Time {
    /// End time \[s\]; 0: run until steady (die only), at most `t_max`. Default 0.01.
    pub t_end: f64,
    /// Die only: the longest run when `t_end` = 0 \[s\]; a run that is not steady by then ends
    /// with status "not-steady". Default 0.2.
    pub t_max: f64,
    /// Time step \[s\]; 0: the smallest of the CFL, viscous and body-force bounds. Default 0.
    pub dt: f64,
}

impl Default for Time {
    fn default() -> Self {
        Time {
            t_end: 0.01,
            t_max: 0.2,
            dt: 0.0,
        }
    }
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Times \[s\] at which profiles (and VTK files) are written, ascending, within [0, t_end];
    /// the final time is always written. Default empty.
    pub times: Vec<f64>,
    /// Write `particles.pvd` and `vtk/*.vtp`. Default true.
    pub vtk: bool,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            times: vec![],
            vtk: true,
        }
    }
}

/// A complete scene.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Name; the default output directory is `out/<name>/`.
    pub name: String,
    /// One line on what the scene is.
    pub description: String,
    /// `[geometry]`.
    pub geometry: Geometry,
    /// `[fluid]`.
    pub fluid: Fluid,
    /// `[forcing]`.
    pub forcing: Forcing,
    /// `[resolution]`.
    pub resolution: Resolution,
    /// `[solver]`.
    pub solver: Solver,
    /// `[observers]`.
    pub observers: Observers,
    /// `[time]`.
    pub time: Time,
    /// `[output]`.
    pub output: Output,
}

/// Built-in scenes: (name, TOML text). Also kept as files in `scenes/`.
pub const BUILT_IN: &[(&str, &str)] = &[
    (
        "poiseuille-newtonian",
        include_str!("../scenes/poiseuille-newtonian.toml"),
    ),
    (
        "channel-second-order",
        include_str!("../scenes/channel-second-order.toml"),
    ),
    (
        "channel-second-order-coarse",
        include_str!("../scenes/channel-second-order-coarse.toml"),
    ),
    ("die-swell", include_str!("../scenes/die-swell.toml")),
    (
        "die-swell-benchmark",
        include_str!("../scenes/die-swell-benchmark.toml"),
    ),
];

/// Upper limit on the particle count, checked before allocation (about 1 kB per particle with
/// neighbour lists).
pub const MAX_PARTICLES: usize = 5_000_000;

/// `e` with ` (hint)` appended to what is allowed.
fn with_hint(e: SceneError, hint: &str) -> SceneError {
    match e {
        SceneError::Invalid {
            key,
            value,
            allowed,
        } => SceneError::Invalid {
            key,
            value,
            allowed: format!("{allowed}; {hint}"),
        },
        other => other,
    }
}

fn invalid(key: &str, value: impl std::fmt::Display, allowed: &str) -> SceneError {
    SceneError::Invalid {
        key: key.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// Quantities derived from a scene (what `swellsph check` prints).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Derived {
    /// Fluid spacing along x \[m\].
    pub dx: f64,
    /// Fluid spacing along y \[m\].
    pub dy: f64,
    /// Smoothing length \[m\].
    pub h: f64,
    /// Kernel support radius κh \[m\].
    pub support_radius: f64,
    /// Boundary layers per wall.
    pub wall_layers: usize,
    /// Fluid particles (die: initially).
    pub n_fluid: usize,
    /// Inflow-buffer particles (die).
    pub n_inflow: usize,
    /// Wall particles (first boundary row).
    pub n_wall: usize,
    /// Dummy particles (further rows).
    pub n_dummy: usize,
    /// Reference velocity \[m/s\].
    pub v_ref: f64,
    /// Sound speed \[m/s\] (ISPH: 0, none).
    pub sound_speed: f64,
    /// CFL bound cfl·h/(c + v) \[s\] (ISPH: isph_cfl·h/v).
    pub dt_cfl: f64,
    /// Viscous bound 0.125 h²/ν \[s\].
    pub dt_viscous: f64,
    /// Body-force bound 0.25 √(h/|F|) \[s\].
    pub dt_force: f64,
    /// The step the bounds give, the smallest of the CFL bound, the viscous bound (unless the
    /// viscous step is implicit) and the body-force bound: the step used when `time.dt` is not
    /// set \[s\].
    pub dt_bounds: f64,
    /// Step used \[s\].
    pub dt: f64,
    /// Which bound sets dt: "cfl", "viscous", "body-force" or "scene".
    pub dt_bound: String,
    /// Reynolds number ρ v H/μ: v the centreline velocity (thesis definition); for the benchmark
    /// die the mean velocity U (ρUH/η).
    pub reynolds: f64,
    /// Deborah number |Ψ1| v/(μ H) (thesis definition).
    pub deborah: f64,
    /// Estimated number of steps.
    pub steps: usize,
}

impl Derived {
    /// The particle spacing `√(dx dy)` \[m\] (the lattice's, on the isotropic benchmark die; the
    /// spacing of particle shifting and of the over-wall flux's wall layers).
    pub fn spacing(&self) -> f64 {
        (self.dx * self.dy).sqrt()
    }
}

impl Scene {
    /// Looks up a built-in scene by name.
    pub fn built_in(name: &str) -> Option<&'static str> {
        BUILT_IN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
    }

    /// Names of the built-in scenes.
    pub fn built_in_names() -> String {
        BUILT_IN
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Parses scene text (no overrides, no validation).
    pub fn parse(text: &str, origin: &str) -> Result<Scene, SceneError> {
        toml::from_str(text).map_err(|e| SceneError::Parse {
            origin: origin.into(),
            message: e.to_string().trim().replace('\n', " "),
        })
    }

    /// Loads a scene by file path or built-in name, applies `--set` overrides and validates.
    pub fn load(spec: &str, sets: &[String]) -> Result<Scene, SceneError> {
        let path = std::path::Path::new(spec);
        let (text, origin) = if path.is_file() {
            let text = std::fs::read_to_string(path).map_err(|e| SceneError::Parse {
                origin: spec.into(),
                message: e.to_string(),
            })?;
            (text, spec.to_string())
        } else if let Some(t) = Scene::built_in(spec) {
            (t.to_string(), format!("built-in `{spec}`"))
        } else {
            return Err(SceneError::NotFound(spec.into(), Scene::built_in_names()));
        };
        let scene = Scene::parse(&text, &origin)?.with_overrides(sets)?;
        scene.validate()?;
        Ok(scene)
    }

    /// The scene with `KEY=VALUE` overrides applied to existing keys.
    pub fn with_overrides(self, sets: &[String]) -> Result<Scene, SceneError> {
        if sets.is_empty() {
            return Ok(self);
        }
        let mut table = toml::Table::try_from(&self).expect("a scene serialises");
        for arg in sets {
            let set_err = |message: String| SceneError::Set {
                arg: arg.clone(),
                message,
            };
            let (key, raw) = arg
                .split_once('=')
                .ok_or_else(|| set_err("expected KEY=VALUE".into()))?;
            let key = key.trim();
            let value: toml::Value =
                match toml::from_str::<toml::Table>(&format!("v = {}", raw.trim())) {
                    Ok(mut t) => t.remove("v").expect("parsed key"),
                    Err(_) => toml::Value::String(raw.trim().to_string()),
                };
            let unknown = || {
                set_err(format!(
                    "`{key}` is not a key of the scene (`swellsph show` lists them all)"
                ))
            };
            let (parents, last) = match key.rsplit_once('.') {
                Some((a, b)) => (a.split('.').collect::<Vec<_>>(), b),
                None => (vec![], key),
            };
            let mut node = &mut table;
            for part in parents {
                node = match node.get_mut(part) {
                    Some(toml::Value::Table(t)) => t,
                    _ => return Err(unknown()),
                };
            }
            match node.get_mut(last) {
                Some(slot) if !slot.is_table() => *slot = value,
                _ => return Err(unknown()),
            }
            // Re-read after each override so that a type error names this argument.
            let text = toml::to_string(&table).expect("table serialises");
            Scene::parse(&text, "--set").map_err(|e| set_err(e.to_string()))?;
        }
        let text = toml::to_string(&table).expect("table serialises");
        Scene::parse(&text, "--set")
    }

    /// The fully resolved scene as TOML (what `swellsph show` prints).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene serialises")
    }

    /// Number of boundary layers per wall: as given, or the fewest covering the support.
    pub fn wall_layers(&self) -> usize {
        if self.resolution.wall_layers > 0 {
            return self.resolution.wall_layers;
        }
        let (dx, dy) = self.spacing();
        let h = self.resolution.h_factor * dx.max(dy);
        (self.resolution.kernel.support() * h / dy - 1e-9).ceil() as usize
    }

    /// Initial fluid spacings (dx, dy) \[m\].
    pub fn spacing(&self) -> (f64, f64) {
        (
            self.length() / self.nx() as f64,
            self.geometry.width / self.resolution.ny as f64,
        )
    }

    /// True for the benchmark die.
    pub fn is_benchmark(&self) -> bool {
        self.geometry.kind == GeometryKind::DieSwellBenchmark
    }

    /// The channel's period or the die's length L \[m\] (exit at x = L): `geometry.length`, or
    /// for the benchmark die `die_length` · H.
    pub fn length(&self) -> f64 {
        if self.is_benchmark() {
            self.geometry.die_length * self.geometry.width
        } else {
            self.geometry.length
        }
    }

    /// Die: the distance past the exit at which particles leave \[m\]: `geometry.outflow_length`,
    /// or for the benchmark die `extrudate_length` · H.
    pub fn outflow_length(&self) -> f64 {
        if self.is_benchmark() {
            self.geometry.extrudate_length * self.geometry.width
        } else {
            self.geometry.outflow_length
        }
    }

    /// Fluid particles along x: `resolution.nx`, or for the benchmark die `die_length` · `ny`
    /// (an isotropic lattice).
    pub fn nx(&self) -> usize {
        if self.is_benchmark() {
            (self.geometry.die_length * self.resolution.ny as f64).round() as usize
        } else {
            self.resolution.nx
        }
    }

    /// Checks every value; the first problem is returned, naming its key.
    pub fn validate(&self) -> Result<(), SceneError> {
        let positive = |key: &str, v: f64, unit: &str| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(invalid(
                    key,
                    v,
                    &format!("must be a positive finite number ({unit})"),
                ))
            }
        };
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(invalid(key, v, "must be finite"))
            }
        };
        positive("geometry.width", self.geometry.width, "m")?;
        positive("geometry.length", self.geometry.length, "m")?;
        self.validate_kind_keys()?;
        positive("fluid.density", self.fluid.density, "kg/m³")?;
        positive("fluid.viscosity", self.fluid.viscosity, "Pa s")?;
        finite("fluid.psi1", self.fluid.psi1)?;
        finite("fluid.psi2_ratio", self.fluid.psi2_ratio)?;
        finite("forcing.body_force", self.forcing.body_force)?;
        let r = &self.resolution;
        if r.nx < 1 {
            return Err(invalid("resolution.nx", r.nx, "must be at least 1"));
        }
        if r.ny < 2 {
            return Err(invalid("resolution.ny", r.ny, "must be at least 2"));
        }
        if self.is_benchmark() {
            if r.ny < 4 {
                return Err(invalid(
                    "resolution.ny",
                    r.ny,
                    "must be at least 4 for the benchmark die (particles across the die)",
                ));
            }
            let cells = self.geometry.die_length * r.ny as f64;
            if (cells - cells.round()).abs() > 1e-9 * cells.max(1.0) {
                return Err(invalid(
                    "geometry.die_length",
                    self.geometry.die_length,
                    &format!(
                        "times resolution.ny = {} must be a whole number of lattice columns (isotropic lattice)",
                        r.ny
                    ),
                ));
            }
        }
        if !(1.0..=3.0).contains(&r.h_factor) {
            return Err(invalid(
                "resolution.h_factor",
                r.h_factor,
                "must lie in [1, 3] (h over the largest spacing)",
            ));
        }
        if r.wall_layers > 64 {
            return Err(invalid(
                "resolution.wall_layers",
                r.wall_layers,
                "must lie in [0, 64] (0: automatic)",
            ));
        }
        let (dx, dy) = self.spacing();
        let h = r.h_factor * dx.max(dy);
        let radius = r.kernel.support() * h;
        if !self.is_benchmark() && self.geometry.length < 2.0 * radius {
            return Err(invalid(
                "geometry.length",
                self.geometry.length,
                &format!(
                    "must be at least two kernel radii ({:.4e} m) for periodicity",
                    2.0 * radius
                ),
            ));
        }
        let layers = self.wall_layers();
        if layers as f64 * dy < radius * (1.0 - 1e-9) {
            return Err(invalid(
                "resolution.wall_layers",
                r.wall_layers,
                &format!(
                    "{layers} layers of {dy:.3e} m do not cover the kernel support {radius:.3e} m"
                ),
            ));
        }
        // Die: the die, the inflow buffer and an extrudate up to the outflow limit (up to twice
        // as wide as the die).
        let columns = if self.is_die() {
            self.nx() + self.inflow_columns() + (2.0 * self.outflow_length() / dx).min(1e9) as usize
        } else {
            r.nx
        };
        let total = columns.saturating_mul(r.ny + 2 * layers);
        if total > MAX_PARTICLES {
            return Err(invalid(
                "resolution.nx",
                r.nx,
                &format!(
                    "nx × (ny + walls) = {total} particles exceeds the limit {MAX_PARTICLES} (about {:.1} GB)",
                    total as f64 * 1e3 / 1e9
                ),
            ));
        }
        let s = &self.solver;
        if s.kind == SolverKind::Isph && s.stress_divergence == 1 {
            return Err(invalid(
                "solver.stress_divergence",
                s.stress_divergence,
                "must be 2, 3 or 4 with solver.kind = \"isph\" (Case 1 folds the pressure into the stress; the projection needs it apart)",
            ));
        }
        if !(s.isph_cfl > 0.0 && s.isph_cfl <= 1.0) {
            return Err(invalid("solver.isph_cfl", s.isph_cfl, "must lie in (0, 1]"));
        }
        if s.ppe.method == PpeMethod::Lu && s.ppe.preconditioner != PpePreconditioner::Jacobi {
            return Err(invalid(
                "solver.ppe.preconditioner",
                format!("\"{}\"", s.ppe.preconditioner.name()),
                "must be \"jacobi\" (the default) with solver.ppe.method = \"lu\": a direct solve takes no preconditioner",
            ));
        }
        if !(s.ppe.tolerance > 0.0 && s.ppe.tolerance <= 1e-2) {
            return Err(invalid(
                "solver.ppe.tolerance",
                s.ppe.tolerance,
                "must lie in (0, 1e-2]",
            ));
        }
        if !(s.ppe.volume_tolerance >= 0.0 && s.ppe.volume_tolerance <= 1e-3) {
            return Err(invalid(
                "solver.ppe.volume_tolerance",
                s.ppe.volume_tolerance,
                "must lie in [0, 1e-3]",
            ));
        }
        if !(0.0..=1.0).contains(&s.ppe.density_invariance) {
            return Err(invalid(
                "solver.ppe.density_invariance",
                s.ppe.density_invariance,
                "must lie in [0, 1] (0: none; 1: the full density-invariant correction each step)",
            ));
        }
        if s.ppe.max_iterations == 0 || s.ppe.max_iterations > 1_000_000 {
            return Err(invalid(
                "solver.ppe.max_iterations",
                s.ppe.max_iterations,
                "must lie in [1, 1000000]",
            ));
        }
        if !(1..=4).contains(&s.stress_divergence) {
            return Err(invalid(
                "solver.stress_divergence",
                s.stress_divergence,
                "must be 1, 2, 3 or 4 (the thesis's Cases)",
            ));
        }
        if s.psi1_treatment == Psi1Treatment::SemiImplicit && s.stress_divergence == 4 {
            return Err(invalid(
                "solver.psi1_treatment",
                "semi-implicit",
                "needs solver.stress_divergence = 1, 2 or 3 (Case 4 expands the divergence of DA/Dt itself)",
            ));
        }
        if s.viscous_term == ViscousTerm::FullStress && s.stress_divergence != 3 {
            return Err(invalid(
                "solver.viscous_term",
                "full-stress",
                "needs solver.stress_divergence = 3 (Cases 1 and 2 already take the divergence of μ(L + Lᵀ))",
            ));
        }
        if s.viscous_step == ViscousStep::Implicit && s.stress_divergence != 3 {
            return Err(invalid(
                "solver.viscous_step",
                "implicit",
                "needs solver.stress_divergence = 3 (the Laplacian viscous term of Case 3)",
            ));
        }
        if !(0.0..=1.0).contains(&s.density_diffusion) {
            return Err(invalid(
                "solver.density_diffusion",
                s.density_diffusion,
                "must lie in [0, 1] (0: none; δ-SPH uses about 0.1)",
            ));
        }
        if s.reorder_interval > 1_000_000 {
            return Err(invalid(
                "solver.reorder_interval",
                s.reorder_interval,
                "must lie in 0 ..= 1000000 (steps between re-sorts by cell; 0: never)",
            ));
        }
        if !(0.0..=10.0).contains(&s.shifting) {
            return Err(invalid(
                "solver.shifting",
                s.shifting,
                "must lie in [0, 10] (0: none; δ+-SPH uses 4)",
            ));
        }
        if !(0.0..=1.0).contains(&s.xsph_epsilon) {
            return Err(invalid(
                "solver.xsph_epsilon",
                s.xsph_epsilon,
                "must lie in [0, 1]",
            ));
        }
        if !(s.cfl > 0.0 && s.cfl <= 1.0) {
            return Err(invalid("solver.cfl", s.cfl, "must lie in (0, 1]"));
        }
        if !(s.delta > 0.0 && s.delta <= 0.1) {
            return Err(invalid("solver.delta", s.delta, "must lie in (0, 0.1]"));
        }
        positive(
            "solver.sound_speed_multiplier",
            s.sound_speed_multiplier,
            "–",
        )?;
        if !(s.sound_speed >= 0.0 && s.sound_speed.is_finite()) {
            return Err(invalid(
                "solver.sound_speed",
                s.sound_speed,
                "must be ≥ 0 m/s (0: from (3.38))",
            ));
        }
        if !(s.reference_velocity >= 0.0 && s.reference_velocity.is_finite()) {
            return Err(invalid(
                "solver.reference_velocity",
                s.reference_velocity,
                "must be ≥ 0 m/s (0: Poiseuille estimate)",
            ));
        }
        finite("solver.p0", s.p0)?;
        if !(s.max_density_deviation > 0.0 && s.max_density_deviation <= 1.0) {
            return Err(invalid(
                "solver.max_density_deviation",
                s.max_density_deviation,
                "must lie in (0, 1]",
            ));
        }
        let die = self.is_die();
        if die {
            self.validate_die()?;
        } else if self.forcing.target_velocity != 0.0 {
            return Err(invalid(
                "forcing.target_velocity",
                self.forcing.target_velocity,
                "is only available for geometry.kind = \"die-swell\" (use 0)",
            ));
        } else if self.forcing.mean_velocity != 0.0 {
            return Err(invalid(
                "forcing.mean_velocity",
                self.forcing.mean_velocity,
                "is only available for geometry.kind = \"die-swell-benchmark\" (use 0)",
            ));
        }
        let t_end_ok = (self.time.t_end > 0.0 && self.time.t_end.is_finite())
            || (die && self.time.t_end == 0.0);
        if !t_end_ok {
            return Err(invalid(
                "time.t_end",
                self.time.t_end,
                if die {
                    "must be ≥ 0 s (0: run until steady, at most time.t_max)"
                } else {
                    "must be a positive finite number (s)"
                },
            ));
        }
        positive("time.t_max", self.time.t_max, "s")?;
        if !(self.time.dt >= 0.0 && self.time.dt.is_finite()) {
            return Err(invalid(
                "time.dt",
                self.time.dt,
                "must be ≥ 0 s (0: automatic)",
            ));
        }
        let mut last = 0.0;
        let limit = self.time_limit();
        for &t in &self.output.times {
            if !(0.0..=limit).contains(&t) {
                return Err(invalid(
                    "output.times",
                    t,
                    &format!(
                        "every time must lie in [0, {limit}] s (t_end, or t_max when t_end = 0)"
                    ),
                ));
            }
            if t < last {
                return Err(invalid("output.times", t, "times must be ascending"));
            }
            last = t;
        }
        let v = self.reference_velocity();
        if !(v > 0.0 && v.is_finite()) {
            return Err(invalid(
                "solver.reference_velocity",
                s.reference_velocity,
                "must be given (> 0 m/s) when the body force gives no Poiseuille estimate",
            ));
        }
        Ok(())
    }

    /// Reference velocity \[m/s\]: given; else the target velocity; else the Poiseuille
    /// centreline value ρFH²/(8μ).
    pub fn reference_velocity(&self) -> f64 {
        if self.solver.reference_velocity > 0.0 {
            self.solver.reference_velocity
        } else if self.is_benchmark() {
            // The developed profile's centreline velocity.
            1.5 * self.forcing.mean_velocity
        } else if self.forcing.target_velocity > 0.0 {
            self.forcing.target_velocity
        } else {
            self.fluid.density * self.forcing.body_force.abs() * self.geometry.width.powi(2)
                / (8.0 * self.fluid.viscosity)
        }
    }

    /// The body force at t = 0 \[N/kg\]: `forcing.body_force`, or with a target velocity and a
    /// zero body force the Poiseuille estimate 1.02 · 8μv/(ρH²) (physics.md §6.2: +2 % exit loss).
    pub fn initial_body_force(&self) -> f64 {
        if self.is_benchmark() {
            return self.benchmark_body_force();
        }
        let v = self.forcing.target_velocity;
        if v > 0.0 && self.forcing.body_force == 0.0 {
            1.02 * 8.0 * self.fluid.viscosity * v
                / (self.fluid.density * self.geometry.width.powi(2))
        } else {
            self.forcing.body_force
        }
    }

    /// True for the die geometries (the thesis's die and the benchmark die).
    pub fn is_die(&self) -> bool {
        matches!(
            self.geometry.kind,
            GeometryKind::DieSwell | GeometryKind::DieSwellBenchmark
        )
    }

    /// The benchmark die's body force \[N/kg\]: the one that drives the fully developed slit flow
    /// at mean velocity U, `12 η U/(ρ H²)` (Poiseuille: ∂p/∂x = −12ηU/H²).
    pub fn benchmark_body_force(&self) -> f64 {
        12.0 * self.fluid.viscosity * self.forcing.mean_velocity
            / (self.fluid.density * self.geometry.width.powi(2))
    }

    /// The keys of one geometry kind left at their defaults by the others: a key the chosen
    /// geometry does not have is an error (it would be ignored).
    fn validate_kind_keys(&self) -> Result<(), SceneError> {
        let (g0, f0, o0, r0) = (
            Geometry::default(),
            Forcing::default(),
            Observers::default(),
            Resolution::default(),
        );
        let (g, f, o) = (&self.geometry, &self.forcing, &self.observers);
        let not_here = |key: &str, value: String, kind: &str| {
            Err(invalid(
                key,
                value,
                &format!("is not a key of geometry.kind = \"{kind}\" (leave it out)"),
            ))
        };
        if self.is_benchmark() {
            let kind = "die-swell-benchmark";
            if g.length != g0.length {
                return not_here("geometry.length", g.length.to_string(), kind)
                    .map_err(|e| with_hint(e, "the die is geometry.die_length · width"));
            }
            if g.outflow_length != g0.outflow_length {
                return not_here(
                    "geometry.outflow_length",
                    g.outflow_length.to_string(),
                    kind,
                )
                .map_err(|e| with_hint(e, "the extrudate is geometry.extrudate_length · width"));
            }
            if self.resolution.nx != r0.nx {
                return not_here("resolution.nx", self.resolution.nx.to_string(), kind)
                    .map_err(|e| with_hint(e, "the lattice is isotropic: nx = die_length · ny"));
            }
            if f.target_velocity != f0.target_velocity {
                return not_here(
                    "forcing.target_velocity",
                    f.target_velocity.to_string(),
                    kind,
                )
                .map_err(|e| with_hint(e, "set forcing.mean_velocity"));
            }
            if f.body_force != f0.body_force {
                return not_here("forcing.body_force", f.body_force.to_string(), kind)
                    .map_err(|e| with_hint(e, "it is 12 η U/(ρ H²) for forcing.mean_velocity U"));
            }
            if o.swell_stations != o0.swell_stations {
                return not_here(
                    "observers.swell_stations",
                    format!("{:?}", o.swell_stations),
                    kind,
                )
                .map_err(|e| with_hint(e, "set observers.plateau"));
            }
            if o.profile_station != o0.profile_station {
                return not_here(
                    "observers.profile_station",
                    o.profile_station.to_string(),
                    kind,
                )
                .map_err(|e| with_hint(e, "it is the middle of the die"));
            }
            let u = f.mean_velocity;
            if !(u > 0.0 && u.is_finite()) {
                return Err(invalid(
                    "forcing.mean_velocity",
                    u,
                    "must be a positive finite number (m/s) for the benchmark die",
                ));
            }
            if !(g.die_length > 0.0 && g.die_length.is_finite()) {
                return Err(invalid(
                    "geometry.die_length",
                    g.die_length,
                    "must be a positive finite number (in units of H)",
                ));
            }
            let [a, b] = o.plateau;
            if !(a > 0.0 && b >= a && b.is_finite()) {
                return Err(invalid(
                    "observers.plateau",
                    format!("[{a}, {b}]"),
                    "must be [a, b] with 0 < a ≤ b (in units of H past the exit)",
                ));
            }
            if !(g.extrudate_length.is_finite() && g.extrudate_length > b) {
                return Err(invalid(
                    "geometry.extrudate_length",
                    g.extrudate_length,
                    &format!(
                        "must reach past the plateau's end, observers.plateau[1] = {b} (in units of H)"
                    ),
                ));
            }
        } else {
            let kind = if self.is_die() {
                "die-swell"
            } else {
                "channel"
            };
            if g.die_length != g0.die_length {
                return not_here("geometry.die_length", g.die_length.to_string(), kind);
            }
            if g.extrudate_length != g0.extrudate_length {
                return not_here(
                    "geometry.extrudate_length",
                    g.extrudate_length.to_string(),
                    kind,
                );
            }
            if f.mean_velocity != f0.mean_velocity {
                return not_here("forcing.mean_velocity", f.mean_velocity.to_string(), kind);
            }
            if f.initial_velocity != f0.initial_velocity {
                return not_here(
                    "forcing.initial_velocity",
                    format!("{:?}", f.initial_velocity).to_lowercase(),
                    kind,
                );
            }
            if o.plateau != o0.plateau {
                return not_here("observers.plateau", format!("{:?}", o.plateau), kind);
            }
        }
        Ok(())
    }

    /// Die: columns of the inflow buffer, covering two kernel radii upstream of the inlet (so
    /// that the buffer particles a fluid particle sees have complete neighbourhoods themselves).
    pub fn inflow_columns(&self) -> usize {
        let (dx, dy) = self.spacing();
        let radius = self.resolution.kernel.support() * self.resolution.h_factor * dx.max(dy);
        (2.0 * radius / dx - 1e-9).ceil() as usize
    }

    /// The time the run may last \[s\]: `t_end`, or `t_max` when `t_end` = 0.
    pub fn time_limit(&self) -> f64 {
        if self.time.t_end > 0.0 {
            self.time.t_end
        } else {
            self.time.t_max
        }
    }

    /// Absolute x of the swell stations \[m\].
    pub fn swell_stations_x(&self) -> Vec<f64> {
        let exit = self.length();
        if self.is_benchmark() {
            let [a, b] = self.observers.plateau;
            let n = ((b - a) / 0.5 + 1e-9).floor() as usize;
            return (0..=n)
                .map(|k| exit + (a + 0.5 * k as f64) * self.geometry.width)
                .collect();
        }
        self.observers
            .swell_stations
            .iter()
            .map(|d| exit + d)
            .collect()
    }

    /// Absolute x of the profile station \[m\].
    pub fn profile_station_x(&self) -> f64 {
        if self.is_benchmark() {
            return 0.5 * self.length();
        }
        self.geometry.length - self.observers.profile_station
    }

    fn validate_die(&self) -> Result<(), SceneError> {
        let g = &self.geometry;
        let o = &self.observers;
        let f = &self.forcing;
        let (dx, dy) = self.spacing();
        let radius = self.resolution.kernel.support() * self.resolution.h_factor * dx.max(dy);
        if self.is_benchmark() {
            let end = self.observers.plateau[1] * g.width;
            if self.outflow_length() < end + radius {
                return Err(invalid(
                    "geometry.extrudate_length",
                    g.extrudate_length,
                    &format!(
                        "must reach at least one kernel radius ({radius:.3e} m) past the plateau's end ({} H past the exit)",
                        self.observers.plateau[1]
                    ),
                ));
            }
        } else {
            if o.swell_stations.is_empty() {
                return Err(invalid(
                    "observers.swell_stations",
                    "[]",
                    "must name at least one station (m past the exit)",
                ));
            }
            let mut last = 0.0;
            for &s in &o.swell_stations {
                if !(s > last && s.is_finite()) {
                    return Err(invalid(
                        "observers.swell_stations",
                        s,
                        "stations must be positive distances past the exit, ascending (m)",
                    ));
                }
                last = s;
            }
            if !(g.outflow_length >= last + radius && g.outflow_length.is_finite()) {
                return Err(invalid(
                    "geometry.outflow_length",
                    g.outflow_length,
                    &format!(
                        "must reach at least one kernel radius ({radius:.3e} m) past the last swell station ({last} m past the exit)"
                    ),
                ));
            }
            if !(o.profile_station > 0.0 && o.profile_station < g.length) {
                return Err(invalid(
                    "observers.profile_station",
                    o.profile_station,
                    &format!(
                        "must lie in (0, geometry.length = {}) m before the exit",
                        g.length
                    ),
                ));
            }
        }
        if !(o.sample_interval > 0.0 && o.sample_interval.is_finite()) {
            return Err(invalid(
                "observers.sample_interval",
                o.sample_interval,
                "must be a positive finite number (s)",
            ));
        }
        if !(o.steady_window >= o.sample_interval && o.steady_window.is_finite()) {
            return Err(invalid(
                "observers.steady_window",
                o.steady_window,
                "must be finite and at least observers.sample_interval (s)",
            ));
        }
        if !(o.steady_tolerance > 0.0 && o.steady_tolerance < 1.0) {
            return Err(invalid(
                "observers.steady_tolerance",
                o.steady_tolerance,
                "must lie in (0, 1)",
            ));
        }
        if !(f.target_velocity >= 0.0 && f.target_velocity.is_finite()) {
            return Err(invalid(
                "forcing.target_velocity",
                f.target_velocity,
                "must be ≥ 0 m/s (0: fixed body force)",
            ));
        }
        if !(f.controller_gain > 0.0 && f.controller_gain <= 20.0) {
            return Err(invalid(
                "forcing.controller_gain",
                f.controller_gain,
                "must lie in (0, 20]",
            ));
        }
        if !(f.controller_tolerance > 0.0 && f.controller_tolerance < 0.5) {
            return Err(invalid(
                "forcing.controller_tolerance",
                f.controller_tolerance,
                "must lie in (0, 0.5)",
            ));
        }
        if !self.is_benchmark() && f.target_velocity == 0.0 && f.body_force <= 0.0 {
            return Err(invalid(
                "forcing.body_force",
                f.body_force,
                "must be > 0 N/kg for a die without forcing.target_velocity",
            ));
        }
        Ok(())
    }

    /// Ψ2 \[Pa s²\] = ratio · Ψ1.
    pub fn psi2(&self) -> f64 {
        self.fluid.psi2_ratio * self.fluid.psi1
    }

    /// The second-order fluid of `[fluid]` (μ, Ψ1, Ψ2 = ratio · Ψ1, form), whatever
    /// `fluid.model` says.
    pub fn second_order_fluid(&self) -> crate::fluid::SecondOrderFluid {
        crate::fluid::SecondOrderFluid {
            mu: self.fluid.viscosity,
            psi1: self.fluid.psi1,
            psi2: self.psi2(),
            form: self.fluid.form,
        }
    }

    /// Derived numbers (assumes a validated scene).
    pub fn derived(&self) -> Derived {
        let (dx, dy) = self.spacing();
        let h = self.resolution.h_factor * dx.max(dy);
        let support_radius = self.resolution.kernel.support() * h;
        let layers = self.wall_layers();
        let nx = self.nx();
        let die = self.is_die();
        let inflow = if die { self.inflow_columns() } else { 0 };
        let v = self.reference_velocity();
        let rho = self.fluid.density;
        let mu = self.fluid.viscosity;
        let nu = mu / rho;
        let l0 = self.geometry.width;
        let f = self.initial_body_force().abs();
        let s = &self.solver;
        let sound_speed = if s.sound_speed > 0.0 {
            s.sound_speed
        } else {
            // (3.38): c² = β max(v²/δ, μ v/(ρ0 δ L0), F L0/δ). The benchmark die leaves out the
            // body-force term: its force is balanced by viscosity, not by a pressure ρ F L0
            // (the die's pressure stays near p0, the exit's perturbation is the viscous term's).
            let force_term = if self.is_benchmark() {
                0.0
            } else {
                f * l0 / s.delta
            };
            let c2 = (v * v / s.delta)
                .max(mu * v / (rho * s.delta * l0))
                .max(force_term);
            (s.sound_speed_multiplier * c2).sqrt()
        };
        let isph = s.kind == SolverKind::Isph;
        // ISPH: no equation of state, so no sound speed in the step.
        let sound_speed = if isph { 0.0 } else { sound_speed };
        let dt_cfl = if isph {
            s.isph_cfl * h / v
        } else {
            s.cfl * h / (sound_speed + v)
        };
        // The implicit viscous step removes the viscous bound (reported, not applied).
        let dt_viscous = 0.125 * h * h / nu;
        let dt_viscous_bound = if s.viscous_step == ViscousStep::Implicit {
            f64::INFINITY
        } else {
            dt_viscous
        };
        let dt_force = if f > 0.0 {
            0.25 * (h / f).sqrt()
        } else {
            f64::INFINITY
        };
        let dt_bounds = dt_cfl.min(dt_viscous_bound).min(dt_force);
        let (dt, dt_bound) = if self.time.dt > 0.0 {
            (self.time.dt, "scene")
        } else if dt_cfl <= dt_viscous_bound && dt_cfl <= dt_force {
            (dt_cfl, "cfl")
        } else if dt_viscous_bound <= dt_force {
            (dt_viscous, "viscous")
        } else {
            (dt_force, "body-force")
        };
        let psi1 = if self.fluid.model == Model::Newtonian {
            0.0
        } else {
            self.fluid.psi1
        };
        Derived {
            dx,
            dy,
            h,
            support_radius,
            wall_layers: layers,
            n_fluid: nx * self.resolution.ny,
            n_inflow: if die { inflow * self.resolution.ny } else { 0 },
            n_wall: 2 * (nx + inflow),
            n_dummy: 2 * (nx + inflow) * (layers - 1),
            v_ref: v,
            sound_speed,
            dt_cfl,
            dt_viscous,
            dt_force,
            dt_bounds,
            dt,
            dt_bound: dt_bound.into(),
            // The benchmark die: Re = ρUH/η with the mean velocity U; the thesis's die: the
            // centreline velocity.
            reynolds: if self.is_benchmark() {
                rho * self.forcing.mean_velocity * l0 / mu
            } else {
                rho * v * l0 / mu
            },
            deborah: psi1.abs() * v / (mu * l0),
            steps: (self.time_limit() / dt).ceil() as usize,
        }
    }
}
