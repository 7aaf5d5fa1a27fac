//! # C12 — Reynolds and Deborah numbers
//!
//! Source: thesis §4.4 and Table 4-1 (the De sweep at Re = 5 and 10), §4.3.2, §4.4.2–4.4.6;
//! physics.md §3.6.
//!
//! Goal: the definitions `Re = ρ v H/μ` and `De = |Ψ1| v/(μ H)` (v the centreline velocity,
//! H = 0.01 m the die width) as implemented in `Scene::derived` reproduce every (v, Ψ1) → De pair
//! the thesis quotes.
//!
//! Setup: for each quoted pair, the scene with `solver.reference_velocity = v`,
//! `fluid.psi1 = −|Ψ1|`, μ = 10 Pa s, ρ = 1000 kg/m³, H = 0.01 m; compare `derived().deborah` and
//! `derived().reynolds` with the quoted values.
//!
//! Parameters: Table 4-1 (v = 5 m/s: |Ψ1| = 4e-4, 2e-3, 4e-3, 6e-3; v = 10 m/s: 2e-4, 1e-3,
//! 2e-3, 3e-3, 4e-3, 5e-3), §4.3.2 (3.6 m/s, 2e-3 → 0.072), §4.4.2 (3.4, 2.8e-3 → 0.0952),
//! §4.4.4 (2, 4e-3 → 0.08; 10, 4e-3 → 0.4), §4.4.6 (6.8, 4e-3 → 0.272).
//!
//! Acceptance: max relative deviation ≤ 1e-12: every quoted value is exact decimal arithmetic of
//! the definitions, so only rounding may remain. §4.4.3's "De = 0.38" at v ≈ 9.0 m/s is reported
//! as the thesis inconsistency it is (the definition gives 0.36), not counted.

use crate::harness::Measurement;
use swellsph::register::Status;
use swellsph::scene::Scene;

fn groups(v: f64, psi1: f64) -> (f64, f64) {
    let mut s = Scene::default();
    s.solver.reference_velocity = v;
    s.fluid.psi1 = -psi1;
    s.fluid.viscosity = 10.0;
    s.fluid.density = 1000.0;
    s.geometry.width = 0.01;
    s.validate().expect("valid scene");
    let d = s.derived();
    (d.reynolds, d.deborah)
}

pub fn check() -> Measurement {
    // (v [m/s], |Ψ1| [Pa s²], quoted De, quoted Re, where)
    let quoted: &[(f64, f64, f64, f64, &str)] = &[
        (5.0, 4e-4, 0.02, 5.0, "Table 4-1"),
        (5.0, 2e-3, 0.1, 5.0, "Table 4-1"),
        (5.0, 4e-3, 0.2, 5.0, "Table 4-1"),
        (5.0, 6e-3, 0.3, 5.0, "Table 4-1"),
        (10.0, 2e-4, 0.02, 10.0, "Table 4-1"),
        (10.0, 1e-3, 0.1, 10.0, "Table 4-1"),
        (10.0, 2e-3, 0.2, 10.0, "Table 4-1"),
        (10.0, 3e-3, 0.3, 10.0, "Table 4-1"),
        (10.0, 4e-3, 0.4, 10.0, "Table 4-1"),
        (10.0, 5e-3, 0.5, 10.0, "Table 4-1"),
        (3.6, 2e-3, 0.072, 3.6, "§4.3.2"),
        (3.4, 2.8e-3, 0.0952, 3.4, "§4.4.2"),
        (2.0, 4e-3, 0.08, 2.0, "§4.4.4"),
        (10.0, 4e-3, 0.4, 10.0, "§4.4.4"),
        (6.8, 4e-3, 0.272, 6.8, "§4.4.6"),
    ];
    let mut worst: f64 = 0.0;
    let mut m = Measurement::at_most(0.0, 1e-12, Status::Reproduced);
    for &(v, psi, de_q, re_q, src) in quoted {
        let (re, de) = groups(v, psi);
        let e = ((de - de_q) / de_q).abs().max(((re - re_q) / re_q).abs());
        worst = worst.max(e);
        m.detail(format!(
            "{src:<9} v = {v:<4} |Ψ1| = {psi:.1e}: De = {de:.4} (quoted {de_q}), Re = {re:.3}"
        ));
    }
    m.value = worst;
    let (_, de9) = groups(9.0, 4e-3);
    m.require(
        (de9 - 0.36).abs() < 1e-12,
        format!("§4.4.3 (v = 9.0 m/s): the definition gives De = {de9:.4}; the thesis prints 0.38 (inconsistent)"),
    );
    let (_, de4) = groups(4.0, 2e-3);
    m.detail(format!(
        "§4.3.2 with the analytic 4.0 m/s instead of the printed 3.6: De = {de4:.3}"
    ));
    m
}
