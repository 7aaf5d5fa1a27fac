//! Fluid models (thesis ch. 2, §4.4.1; physics.md §3) and the seam the solver sees them through.
//!
//! A model knows nothing of particles or neighbours: it turns a particle's velocity gradient and
//! its own per-particle state into a stress. [`FluidModel`] is the seam (the solver is generic
//! over it, static dispatch): a model names its per-particle state ([`FluidModel::State`], kept
//! by the solver, saved in checkpoints, moved with the particles through the open boundaries),
//! advances it once per step (its rate equation) and returns the elastic stress. A new model is
//! one file here implementing [`FluidModel`], plus its scene keys.
//!
//! The algebraic laws, whose extra stress is a function `T(L, DA/Dt)` of the velocity gradient and
//! the material rate of `A` ([`ConstitutiveLaw`]: [`Newtonian`], the eight forms of the
//! [`SecondOrderFluid`]), are fluid models through one generic implementation: their state is the
//! lagged `Aⁿ⁻¹` of the rate scheme ([`Lagged`]).
//!
//! Conventions: `L_ab = ∂v_a/∂x_b` (thesis `L_ij = v_i,j`), `A = L + Lᵀ` (= A1 = 2D), the extra
//! stress `T` (viscous + elastic) with `σ = −p I + T`. Signs of Ψ1 follow the **thesis**: Ψ1 < 0
//! gives N1 > 0 and swelling with the default form Ab.
//!
//! **Mapping to standard rheology** (Bird et al., tension-positive; physics.md §3.5): with form Ab,
//! `Ψ1_standard = −2 Ψ1_thesis` and `Ψ2_standard = Ψ2_thesis`; in Coleman–Noll form
//! `T = μ A1 + α1 A2 + α2 A1²` the thesis's Ab has `α1 = Ψ1`, `α2 = Ψ2 − 2Ψ1`.

mod newtonian;
mod second_order;

pub use newtonian::Newtonian;
pub use second_order::{
    convected_derivative, open_form_ab, Derivative, Family, Form, SecondOrderFluid,
};

use nalgebra::{Matrix2, Vector2};
use serde::{de::DeserializeOwned, Serialize};

/// A fluid model as the solver sees it: a per-particle state, its rate equation and the stress.
/// The seam at which research swaps models; the solver is generic over it (static dispatch).
///
/// The solver's stress pass calls [`FluidModel::elastic_stress`] once per particle and step, with
/// the velocity gradient `L_i` (3.16) at the particle; the viscous part `η∇²v` of the stress
/// divergence is the solver's (Laplacian (3.37)) with `η =` [`FluidModel::viscosity`].
pub trait FluidModel: Copy + Send + Sync + std::fmt::Debug {
    /// The per-particle state the model carries from step to step (zero-initialised at rest by
    /// `Default`).
    type State: Copy
        + Default
        + Send
        + Sync
        + std::fmt::Debug
        + PartialEq
        + Serialize
        + DeserializeOwned;

    /// The viscosity of the viscous operator η \[Pa s\].
    fn viscosity(&self) -> f64;

    /// Whether the model has an elastic stress `ε` beside `ηA`. A model without one lets the
    /// solver skip the stress pass.
    fn is_elastic(&self) -> bool;

    /// The coefficient `c` of `DA/Dt` in the stress, `∂T/∂(DA/Dt) = c·I` \[Pa s²\] (0 for a model
    /// without one). The semi-implicit treatment moves `c DA/Dt` into the velocity solve
    /// ([`crate::helmholtz`]).
    fn rate_coefficient(&self) -> f64;

    /// The elastic stress `ε_i` \[Pa\] of a particle with velocity gradient `l` \[1/s\] after a
    /// step `dt` \[s\], advancing the particle's `state` over the step. `lagged`: the rate term
    /// `c DA/Dt` is part of the stress (false: the semi-implicit treatment solves it with the
    /// velocity instead, and the stress leaves it out).
    fn elastic_stress(
        &self,
        l: &Matrix2<f64>,
        state: &mut Self::State,
        dt: f64,
        lagged: bool,
    ) -> Matrix2<f64>;

    /// Case 4 (thesis §4.4.2, the expanded (4.8)/(4.9)): `(∇·T, ε)` at a particle with velocity
    /// gradient `l` and gradient derivatives `g[j] = ∂_j L` (`(g[j])_ab = ∂_j∂_b v_a`, from the
    /// Hessians (3.36)), by the chain rule `(∇·T)_a = Σ_j ∂_j T_aj`, advancing `state` and the
    /// lagged `∂_j A` in `grad_state`. `None`: the stress is not an algebraic function of
    /// `(L, DA/Dt)` and cannot be differentiated this way (the scene check refuses Case 4).
    fn expanded_divergence(
        &self,
        l: &Matrix2<f64>,
        g: &[Matrix2<f64>; 2],
        state: &mut Self::State,
        grad_state: &mut [Matrix2<f64>; 2],
        dt: f64,
    ) -> Option<(Vector2<f64>, Matrix2<f64>)>;
}

/// An algebraic law: the extra stress from the velocity gradient and the material rate of A.
/// Every such law is a [`FluidModel`] whose state is the lagged `A` of the rate scheme.
pub trait ConstitutiveLaw: Copy + Send + Sync + std::fmt::Debug {
    /// Shear viscosity μ \[Pa s\].
    fn viscosity(&self) -> f64;

    /// Whether the law has an elastic part `ε = T − μA`. A law without one lets the solver skip
    /// the elastic-stress pass.
    fn is_elastic(&self) -> bool;

    /// Extra stress `T` \[Pa\] from `L` \[1/s\] and `DA/Dt` \[1/s²\].
    fn extra_stress(&self, l: &Matrix2<f64>, da_dt: &Matrix2<f64>) -> Matrix2<f64>;

    /// The coefficient `c` of the material rate in `T`: `∂T/∂(DA/Dt) = c·I` \[Pa s²\] (0 for a
    /// law without one). The semi-implicit treatment moves `c DA/Dt` into the velocity solve
    /// ([`crate::helmholtz`]).
    fn rate_coefficient(&self) -> f64;

    /// Elastic part `ε = T − μA` \[Pa\] (thesis Case 3 computes it in a first loop).
    #[inline]
    fn elastic_stress(&self, l: &Matrix2<f64>, da_dt: &Matrix2<f64>) -> Matrix2<f64> {
        let a = l + l.transpose();
        self.extra_stress(l, da_dt) - a * self.viscosity()
    }
}

/// The algebraic laws as fluid models: state `Aⁿ⁻¹`, rate `DA/Dt ≈ (Aⁿ − Aⁿ⁻¹)/Δt` ([`Lagged`]),
/// elastic stress `ε = T(L, DA/Dt) − μA` (thesis Case 3's first loop).
impl<C: ConstitutiveLaw> FluidModel for C {
    /// `Aⁿ⁻¹ = L + Lᵀ` of the last step.
    type State = Matrix2<f64>;

    fn viscosity(&self) -> f64 {
        ConstitutiveLaw::viscosity(self)
    }

    fn is_elastic(&self) -> bool {
        ConstitutiveLaw::is_elastic(self)
    }

    fn rate_coefficient(&self) -> f64 {
        ConstitutiveLaw::rate_coefficient(self)
    }

    #[inline(always)]
    fn elastic_stress(
        &self,
        l: &Matrix2<f64>,
        a_prev: &mut Matrix2<f64>,
        dt: f64,
        lagged: bool,
    ) -> Matrix2<f64> {
        let a = l + l.transpose();
        let eps = if ConstitutiveLaw::is_elastic(self) {
            let da_dt = if lagged {
                Lagged.rate(&a, a_prev, dt)
            } else {
                Matrix2::zeros()
            };
            ConstitutiveLaw::elastic_stress(self, l, &da_dt)
        } else {
            Matrix2::zeros()
        };
        *a_prev = a;
        eps
    }

    /// `∂_j T = T'(L, R)[∂_j L, ∂_j R]` with `∂_j R` the rate scheme applied to `∂_j A`. Every law
    /// here is at most quadratic in `(L, R)`, so the directional derivative is exactly the central
    /// difference `(T(L + G, R + S) − T(L − G, R − S))/2`, for any law and form.
    #[inline(always)]
    fn expanded_divergence(
        &self,
        l: &Matrix2<f64>,
        g: &[Matrix2<f64>; 2],
        a_prev: &mut Matrix2<f64>,
        ga_prev: &mut [Matrix2<f64>; 2],
        dt: f64,
    ) -> Option<(Vector2<f64>, Matrix2<f64>)> {
        let mu = ConstitutiveLaw::viscosity(self);
        let a = l + l.transpose();
        let r = Lagged.rate(&a, a_prev, dt);
        let mut div = Vector2::zeros();
        for j in 0..2 {
            let ga = g[j] + g[j].transpose();
            let sr = Lagged.rate(&ga, &ga_prev[j], dt);
            let dt_j = (self.extra_stress(&(l + g[j]), &(r + sr))
                - self.extra_stress(&(l - g[j]), &(r - sr)))
                * 0.5;
            div += dt_j.column(j);
            ga_prev[j] = ga;
        }
        let eps = self.extra_stress(l, &r) - a * mu;
        *a_prev = a;
        Some((div, eps))
    }
}

/// How the material rate `DA/Dt` is evaluated per particle. The seam for a semi-implicit
/// treatment of the Ψ1 term (physics.md §3.8).
pub trait RateScheme: Copy + Send + Sync + std::fmt::Debug {
    /// `DA/Dt` from this step's `A`, the previous step's `A` and the step `dt` \[s\].
    fn rate(&self, a_now: &Matrix2<f64>, a_prev: &Matrix2<f64>, dt: f64) -> Matrix2<f64>;
}

/// Lagged backward difference `(Aⁿ − Aⁿ⁻¹)/Δt` following the particle (thesis, implied;
/// physics.md §5.1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lagged;

impl RateScheme for Lagged {
    #[inline]
    fn rate(&self, a_now: &Matrix2<f64>, a_prev: &Matrix2<f64>, dt: f64) -> Matrix2<f64> {
        (a_now - a_prev) / dt
    }
}
