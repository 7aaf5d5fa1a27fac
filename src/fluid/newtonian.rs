//! The Newtonian fluid.

use super::ConstitutiveLaw;
use nalgebra::Matrix2;

/// Newtonian fluid, `T = μA`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newtonian {
    /// μ \[Pa s\].
    pub mu: f64,
}

impl ConstitutiveLaw for Newtonian {
    fn viscosity(&self) -> f64 {
        self.mu
    }
    fn is_elastic(&self) -> bool {
        false
    }
    #[inline]
    fn extra_stress(&self, l: &Matrix2<f64>, _da_dt: &Matrix2<f64>) -> Matrix2<f64> {
        (l + l.transpose()) * self.mu
    }
    fn rate_coefficient(&self) -> f64 {
        0.0
    }
}
