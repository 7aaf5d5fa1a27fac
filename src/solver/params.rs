//! The numerical parameters of a solver, derived from the scene.

use super::OpenBoundary;
use crate::methods::{
    DensityDiffusionForm, PressureGradient, Psi1Treatment, SurfacePressure, ViscousStep,
    ViscousTerm, WallPressure, WallVelocity,
};
use nalgebra::Vector2;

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
    /// Case 3's Newtonian viscous term.
    pub viscous_term: ViscousTerm,
    /// Case 3: time treatment of `μ∇²v` (implicit: in the Helmholtz solve, [`crate::helmholtz`]).
    pub viscous_step: ViscousStep,
    /// δ of the density diffusion term `δ h c Σ_j V_j 2(ρ_j − ρ_i)|F_ij|` (δ-SPH) added to the
    /// continuity equation of fluid particles; 0: none.
    pub density_diffusion: f64,
    /// The pair term of the density diffusion: Molteni & Colagrossi's, or with Antuono's
    /// renormalised-gradient correction.
    pub density_diffusion_form: DensityDiffusionForm,
    /// Particle shifting after each step; `None`: none.
    pub shifting: Option<super::Shifting>,
    /// Steps between re-sorts of the particle storage by cell
    /// ([`super::Sph::reorder_by_cell`]); 0: never.
    pub reorder_interval: usize,
}
