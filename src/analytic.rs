//! Analytic reference solutions used by the verification, the figures and the run summaries.

use std::f64::consts::PI;

/// Transient plane Poiseuille flow from rest (Morris, Fox & Zhu 1997; thesis eq. 4.3), in the
/// physically signed form of physics.md §4: walls at y = 0 and y = H, body force F along +x,
///
/// $$ v_x(y,t) = \frac{F}{2\nu} y (H - y) - \sum_{n=0}^{N-1} \frac{4 F H^2}{\nu \pi^3 (2n+1)^3}
///    \sin\frac{(2n+1)\pi y}{H}\, e^{-(2n+1)^2 \pi^2 \nu t / H^2} $$
///
/// \[m/s\]. `terms` = N; the truncation error at t = 0 is below `F H²/ν · 0.13/N²`.
pub fn poiseuille_transient(y: f64, t: f64, f: f64, nu: f64, height: f64, terms: usize) -> f64 {
    let steady = f / (2.0 * nu) * y * (height - y);
    let sum: f64 = (0..terms)
        .map(|n| {
            let k = (2 * n + 1) as f64;
            4.0 * f * height * height / (nu * PI.powi(3) * k.powi(3))
                * (k * PI * y / height).sin()
                * (-k * k * PI * PI * nu * t / (height * height)).exp()
        })
        .sum();
    steady - sum
}

/// Error of a sampled velocity profile `(y, vx)` against the start-up series
/// ([`poiseuille_transient`], 400 terms) at time `t`, relative to the steady centreline velocity:
///
/// $$ e = \max_k \lvert v_{x,k} - v_x(y_k, t) \rvert \,/\, v_{max}, \qquad v_{max} = \frac{F H^2}{8\nu} $$
///
/// \[–\] (0 for an empty profile). The measure of claim C10 and of the channel runs' summaries.
pub fn poiseuille_profile_error(
    profile: impl IntoIterator<Item = (f64, f64)>,
    t: f64,
    f: f64,
    nu: f64,
    height: f64,
) -> f64 {
    let v_max = f * height * height / (8.0 * nu);
    profile
        .into_iter()
        .map(|(y, vx)| (vx - poiseuille_transient(y, t, f, nu, height, 400)).abs())
        .fold(0.0, f64::max)
        / v_max
}

/// Steady channel flow of the second-order fluid, form Ab (physics.md §3.7): walls at y = 0
/// and y = H, `γ̇ = (ρF/2μ)(H − 2y)`. Returns (vx, Txy, Txx, Tyy, N1) in SI units.
///
/// `vx = (ρF/2μ) y (H − y)`, `Txy = ρF(H/2 − y)`, `Txx = (Ψ2 − 2Ψ1)γ̇²`, `Tyy = Ψ2 γ̇²`,
/// `N1 = −2Ψ1 γ̇²`.
pub fn channel_second_order(
    y: f64,
    rho: f64,
    f: f64,
    mu: f64,
    psi1: f64,
    psi2: f64,
    height: f64,
) -> [f64; 5] {
    let g = rho * f / (2.0 * mu) * (height - 2.0 * y);
    [
        rho * f / (2.0 * mu) * y * (height - y),
        rho * f * (0.5 * height - y),
        (psi2 - 2.0 * psi1) * g * g,
        psi2 * g * g,
        -2.0 * psi1 * g * g,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_matches_the_reference_table() {
        // physics.md §4 table (400 terms): t = 0.0225 s, y/H = 0.25 → 4.0479e-6 m/s.
        let v = poiseuille_transient(0.25e-3, 0.0225, 2e-4, 1e-6, 1e-3, 400);
        assert!((v - 4.0479e-6).abs() < 1e-10, "{v}");
        // Starts from rest (Fourier series of the parabola; 400 terms leave < 1e-10 of v_max).
        assert!(poiseuille_transient(0.5e-3, 0.0, 2e-4, 1e-6, 1e-3, 400).abs() < 1e-10);
    }

    #[test]
    fn channel_wall_values() {
        // physics.md §3.7: wall T_xy 16000 Pa, T_xx 9728 Pa, N1 10240 Pa for Ψ1 = −2e-3, Ψ2 = 0.1Ψ1.
        let [v, txy, txx, tyy, n1] =
            channel_second_order(0.0, 1000.0, 3200.0, 10.0, -2e-3, -2e-4, 0.01);
        assert_eq!(v, 0.0);
        assert!((txy - 16000.0).abs() < 1e-9 && (txx - 9728.0).abs() < 1e-9);
        assert!((tyy + 512.0).abs() < 1e-9 && (n1 - 10240.0).abs() < 1e-9);
    }
}
