//! # C2 — kernel properties
//!
//! Source: thesis §3.1 (the properties a smoothing kernel must have: compact support, symmetry,
//! positivity, monotone decay, normalisation); physics.md §1.
//!
//! Goal: every kernel of `swellsph::kernel` is compact (W = dW/dr = 0 for r ≥ κh), even
//! (∇W(−x) = −∇W(x), W(−x) = W(x)), non-negative, non-increasing in r, and its `dw_dr` is the
//! derivative of its `w`.
//!
//! Setup: property tests (proptest) with a fixed seed, so every run explores the same cases;
//! failing seeds are kept in `proptest-regressions/`. The derivative is compared with a central
//! difference of step δ = 1e-5 h.
//!
//! Parameters: 4000 random cases per kernel, r ∈ [0, 1.2 κh], h ∈ [1e-5, 1] m, directions in the
//! plane; kernels quintic, cubic, Wendland C2.
//!
//! Acceptance: exact for compactness, sign, symmetry and monotonicity (they are exact properties
//! of the formulas; monotonicity is checked as W(r₁) ≥ W(r₂) for r₁ ≤ r₂ and dW/dr ≤ 0). The metric
//! is the worst central-difference mismatch |ΔW/Δr − dW/dr| relative to max_r |dW/dr|, ≤ 1e-6
//! (acceptance bound). Relative to the maximum rather than the local value because dW/dr → 0 at the
//! support edge, where any relative measure is meaningless; the truncation error is
//! δ² W'''/6 ≈ 1e-10 of the maximum and rounding ε W/δ ≈ 1e-11.

use crate::harness::Measurement;
use nalgebra::Vector2;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngAlgorithm, TestRng, TestRunner};
use std::cell::Cell;
use swellsph::kernel::{CubicSpline, Kernel, QuinticSpline, WendlandC2};
use swellsph::register::Status;

const SEED: [u8; 32] = *b"swellsph-C2-kernel-properties-01";

fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        source_file: Some(file!()),
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &SEED))
}

/// Largest |dW/dr| for h = 1, by a fine scan.
fn max_slope<K: Kernel>(k: K) -> f64 {
    (0..=30_000)
        .map(|t| k.dw_dr(t as f64 * 1e-4, 1.0).abs())
        .fold(0.0, f64::max)
}

fn properties<K: Kernel>(k: K, m: &mut Measurement) -> f64 {
    let kappa = k.support();
    let slope = max_slope(k);
    let worst = Cell::new(0.0_f64);
    let strategy = (
        0.0..1.2 * kappa,
        0.0..1.0_f64,
        1e-5..1.0_f64,
        0.0..std::f64::consts::TAU,
    );
    let result = runner(4000).run(&strategy, |(s, frac, h, angle)| {
        let r = s * h;
        let w = k.w(r, h);
        let dw = k.dw_dr(r, h);
        prop_assert!(w >= 0.0, "negative W at s = {s}");
        prop_assert!(dw <= 0.0, "increasing W at s = {s}");
        if s >= kappa {
            prop_assert!(
                w == 0.0 && dw == 0.0,
                "non-zero beyond the support at s = {s}"
            );
        }
        // Monotone: a smaller radius never gives a smaller value.
        let r1 = frac * r;
        prop_assert!(k.w(r1, h) >= w, "W not non-increasing between {r1} and {r}");
        // Even: W and ∇W under x → −x.
        let x = Vector2::new(angle.cos(), angle.sin()) * r;
        prop_assert!(k.grad_w(-x, h) == -k.grad_w(x, h), "∇W not odd");
        prop_assert!(k.w((-x).norm(), h) == k.w(x.norm(), h), "W not even");
        // Derivative against a central difference (away from r = 0, where r − δ < 0).
        let delta = 1e-5 * h;
        if r > delta {
            let fd = (k.w(r + delta, h) - k.w(r - delta, h)) / (2.0 * delta);
            // dW/dr scales as 1/h³: compare in units of max|dW/dr| at this h.
            let e = (fd - dw).abs() / (slope / (h * h * h));
            worst.set(worst.get().max(e));
            prop_assert!(e <= 1e-6, "dW/dr mismatch {e:.2e} at s = {s}");
        }
        Ok(())
    });
    m.require(
        result.is_ok(),
        format!(
            "{} properties hold: {:?}",
            K::NAME,
            result.err().map(|e| e.to_string())
        ),
    );
    m.detail(format!(
        "{:<12} worst |ΔW/Δr − dW/dr| / max|dW/dr| = {:.2e}",
        K::NAME,
        worst.get()
    ));
    worst.get()
}

pub fn check() -> Measurement {
    let mut m = Measurement::at_most(0.0, 1e-6, Status::Reproduced);
    let worst = properties(QuinticSpline, &mut m)
        .max(properties(CubicSpline, &mut m))
        .max(properties(WendlandC2, &mut m));
    m.value = worst;
    m
}
