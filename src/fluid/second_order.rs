//! The second-order fluid in the eight forms of the thesis §4.4.1 (Rivlin–Ericksen (2.2) or CEF
//! (2.3), with one of four convected derivatives), thesis sign convention.

use super::ConstitutiveLaw;
use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

/// Convected derivative of A (thesis Table 2-1), given `DA/Dt`, `L` and `A`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Derivative {
    /// (a) covariant (lower-convected): `DA/Dt + Lᵀ·A + A·L`.
    Covariant,
    /// (b) contravariant (upper-convected): `DA/Dt − L·A − A·Lᵀ`.
    Contravariant,
    /// (c) mixed, the literal reading of the garbled thesis text (physics.md §3.3, uncertain):
    /// `DA/Dt − L·A + A·Lᵀ`. Its correction is antisymmetric and vanishes in steady shear. The
    /// objective alternative `DA/Dt − L·A + A·L` is the one-line change marked in
    /// [`convected_derivative`].
    Mixed,
    /// (d) corotational (Jaumann): `DA/Dt − ω·A + A·ω`, `ω = ½(L − Lᵀ)`; equals ½(a + b).
    Jaumann,
}

/// Form of the second-order fluid (thesis eqs. 2.2, 2.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Family {
    /// Rivlin–Ericksen form (2.2): `T = μA + Ψ1 𝔇A + Ψ2 A·A`.
    RivlinEricksen,
    /// CEF form (2.3), best reading (physics.md §3.2, uncertain):
    /// `T = μA − ½Ψ1 𝔇A + (½Ψ1 + Ψ2) A·A`.
    Cef,
}

/// The eight forms of the thesis §4.4.1: family A (Rivlin–Ericksen) or B (CEF) with convected
/// derivative a–d. Default `Ab`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Form {
    /// Rivlin–Ericksen, covariant.
    Aa,
    /// Rivlin–Ericksen, contravariant (thesis default).
    #[default]
    Ab,
    /// Rivlin–Ericksen, mixed.
    Ac,
    /// Rivlin–Ericksen, Jaumann.
    Ad,
    /// CEF, covariant.
    Ba,
    /// CEF, contravariant.
    Bb,
    /// CEF, mixed.
    Bc,
    /// CEF, Jaumann.
    Bd,
}

impl Form {
    /// All eight forms in thesis order.
    pub const ALL: [Form; 8] = [
        Form::Aa,
        Form::Ab,
        Form::Ac,
        Form::Ad,
        Form::Ba,
        Form::Bb,
        Form::Bc,
        Form::Bd,
    ];

    /// Family and convected derivative.
    pub fn parts(self) -> (Family, Derivative) {
        use Derivative::*;
        use Family::*;
        match self {
            Form::Aa => (RivlinEricksen, Covariant),
            Form::Ab => (RivlinEricksen, Contravariant),
            Form::Ac => (RivlinEricksen, Mixed),
            Form::Ad => (RivlinEricksen, Jaumann),
            Form::Ba => (Cef, Covariant),
            Form::Bb => (Cef, Contravariant),
            Form::Bc => (Cef, Mixed),
            Form::Bd => (Cef, Jaumann),
        }
    }
}

/// `𝔇A` for the given derivative: table of [`Derivative`].
#[inline]
pub fn convected_derivative(
    d: Derivative,
    l: &Matrix2<f64>,
    a: &Matrix2<f64>,
    da_dt: &Matrix2<f64>,
) -> Matrix2<f64> {
    match d {
        Derivative::Covariant => da_dt + l.transpose() * a + a * l,
        Derivative::Contravariant => da_dt - l * a - a * l.transpose(),
        // Objective alternative: `da_dt - l * a + a * l`.
        Derivative::Mixed => da_dt - l * a + a * l.transpose(),
        Derivative::Jaumann => {
            let w = (l - l.transpose()) * 0.5;
            da_dt - w * a + a * w
        }
    }
}

/// Second-order fluid in one of the eight forms, thesis sign convention.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderFluid {
    /// μ \[Pa s\].
    pub mu: f64,
    /// Ψ1 \[Pa s²\], thesis sign (negative swells with Ab).
    pub psi1: f64,
    /// Ψ2 \[Pa s²\].
    pub psi2: f64,
    /// Form (family and derivative).
    pub form: Form,
}

impl ConstitutiveLaw for SecondOrderFluid {
    fn viscosity(&self) -> f64 {
        self.mu
    }
    fn is_elastic(&self) -> bool {
        true
    }
    #[inline]
    fn extra_stress(&self, l: &Matrix2<f64>, da_dt: &Matrix2<f64>) -> Matrix2<f64> {
        let a = l + l.transpose();
        let (family, d) = self.form.parts();
        let da = convected_derivative(d, l, &a, da_dt);
        let aa = a * a;
        match family {
            Family::RivlinEricksen => a * self.mu + da * self.psi1 + aa * self.psi2,
            Family::Cef => {
                a * self.mu - da * (0.5 * self.psi1) + aa * (0.5 * self.psi1 + self.psi2)
            }
        }
    }
    /// Ψ1 (Rivlin–Ericksen forms), −Ψ1/2 (CEF forms).
    fn rate_coefficient(&self) -> f64 {
        match self.form.parts().0 {
            Family::RivlinEricksen => self.psi1,
            Family::Cef => -0.5 * self.psi1,
        }
    }
}

/// The thesis's open forms (4.5)–(4.7) of the default form Ab for incompressible flow, written
/// out component by component as printed (after de-garbling, physics.md §3.4). Used only to
/// check the tensor implementation (claim C13); `dv_dt` is `D L/Dt` (the material rate of the
/// velocity gradient), so that `D A/Dt = D L/Dt + (D L/Dt)ᵀ`.
pub fn open_form_ab(
    mu: f64,
    psi1: f64,
    psi2: f64,
    l: &Matrix2<f64>,
    dl_dt: &Matrix2<f64>,
) -> Matrix2<f64> {
    let (vxx, vxy, vyx, vyy) = (l[(0, 0)], l[(0, 1)], l[(1, 0)], l[(1, 1)]);
    let (dvxx, dvxy, dvyx, dvyy) = (dl_dt[(0, 0)], dl_dt[(0, 1)], dl_dt[(1, 0)], dl_dt[(1, 1)]);
    let txx = 2.0 * mu * vxx
        + psi1 * (2.0 * dvxx - 4.0 * vxx * vxx - 2.0 * vxy * vxy - 2.0 * vxy * vyx)
        + psi2 * (4.0 * vxx * vxx + vxy * vxy + vyx * vyx + 2.0 * vxy * vyx);
    let tyy = 2.0 * mu * vyy
        + psi1 * (2.0 * dvyy - 4.0 * vyy * vyy - 2.0 * vyx * vyx - 2.0 * vyx * vxy)
        + psi2 * (4.0 * vyy * vyy + vyx * vyx + vxy * vxy + 2.0 * vyx * vxy);
    let txy = mu * (vxy + vyx) + psi1 * ((dvxy + dvyx) + 2.0 * vxx * (vxy - vyx));
    Matrix2::new(txx, txy, txy, tyy)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::Newtonian;

    #[test]
    fn steady_shear_viscometric_functions_of_ab() {
        // v_x = γ̇ y: T_xy = μγ̇, T_xx = (Ψ2 − 2Ψ1)γ̇², T_yy = Ψ2 γ̇² (physics.md §3.7).
        let g = 1600.0;
        let law = SecondOrderFluid {
            mu: 10.0,
            psi1: -2e-3,
            psi2: -2e-4,
            form: Form::Ab,
        };
        let t = law.extra_stress(&Matrix2::new(0.0, g, 0.0, 0.0), &Matrix2::zeros());
        assert!((t[(0, 1)] - 16000.0).abs() < 1e-9);
        assert!((t[(0, 0)] - 9728.0).abs() < 1e-9);
        assert!((t[(1, 1)] + 512.0).abs() < 1e-9);
    }

    #[test]
    fn the_rate_coefficient_is_the_derivative_of_t_by_da_dt() {
        // T is affine in DA/Dt with coefficient c·I for every form: T(L, D + E) − T(L, D) = c E.
        let l = Matrix2::new(0.3, 1.2, -0.7, -0.3);
        let d = Matrix2::new(2.0, -1.0, -1.0, 0.5);
        let e = Matrix2::new(0.25, 0.5, 0.5, -0.75);
        for form in Form::ALL {
            let law = SecondOrderFluid {
                mu: 10.0,
                psi1: -4e-3,
                psi2: -4e-4,
                form,
            };
            let c = law.rate_coefficient();
            let diff = law.extra_stress(&l, &(d + e)) - law.extra_stress(&l, &d) - e * c;
            assert!(diff.abs().max() < 1e-15, "{form:?}: {diff}");
        }
        assert_eq!(Newtonian { mu: 1.0 }.rate_coefficient(), 0.0);
    }

    #[test]
    fn jaumann_is_the_mean_of_covariant_and_contravariant() {
        let l = Matrix2::new(0.3, 1.2, -0.7, -0.3);
        let a = l + l.transpose();
        let r = Matrix2::new(0.1, 0.4, 0.4, -0.2);
        let mean = (convected_derivative(Derivative::Covariant, &l, &a, &r)
            + convected_derivative(Derivative::Contravariant, &l, &a, &r))
            * 0.5;
        let j = convected_derivative(Derivative::Jaumann, &l, &a, &r);
        assert!((mean - j).abs().max() < 1e-15);
    }

    #[test]
    fn viscometric_functions_of_all_eight_forms() {
        // physics.md §3.3 table (thesis sign convention), steady simple shear v_x = γ̇y:
        // (form, N1/γ̇², N2/γ̇²) with T_zz = 0 in 2D so N2 = T_yy. Tests the documented readings of
        // the uncertain CEF form (2.3) and of the literal mixed derivative (c).
        let (mu, p1, p2, g) = (10.0, -4e-3, -4e-4, 1234.0);
        let table = [
            (Form::Aa, -2.0 * p1, 2.0 * p1 + p2),
            (Form::Ab, -2.0 * p1, p2),
            (Form::Ac, 0.0, p2),
            (Form::Ad, -2.0 * p1, p1 + p2),
            (Form::Ba, p1, p2 - 0.5 * p1),
            (Form::Bb, p1, p2 + 0.5 * p1),
            (Form::Bc, 0.0, 0.5 * p1 + p2),
            (Form::Bd, p1, p2),
        ];
        let shear = Matrix2::new(0.0, g, 0.0, 0.0);
        let e = 321.0;
        let extension = Matrix2::new(e, 0.0, 0.0, -e);
        for (form, n1, n2) in table {
            let law = SecondOrderFluid {
                mu,
                psi1: p1,
                psi2: p2,
                form,
            };
            let t = law.extra_stress(&shear, &Matrix2::zeros());
            let scale = g * g * p1.abs();
            assert!((t[(0, 1)] - mu * g).abs() < 1e-9 * mu * g, "{form:?}: T_xy");
            assert!(
                ((t[(0, 0)] - t[(1, 1)]) - n1 * g * g).abs() < 1e-12 * scale,
                "{form:?}: N1"
            );
            assert!(
                (t[(1, 1)] - n2 * g * g).abs() < 1e-12 * scale,
                "{form:?}: N2"
            );
            // Steady planar extension: T_xx − T_yy = 4μ ε̇ for every form.
            let te = law.extra_stress(&extension, &Matrix2::zeros());
            assert!(
                ((te[(0, 0)] - te[(1, 1)]) - 4.0 * mu * e).abs() < 1e-9 * mu * e,
                "{form:?}: extension"
            );
        }
    }
}
