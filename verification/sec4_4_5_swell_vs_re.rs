//! # C19 — swell at Re = 10 exceeds swell at Re = 5 at equal De
//!
//! Source: thesis §4.4.5, figs. 4-13 and 4-14 ("the swelling obtained from simulations with
//! the centerline velocity of 10 m/s … is greater than those computed with … 5 m/s"), Table 4-1.
//!
//! Goal: compare the two Table 4-1 studies De by De and classify the claim.
//!
//! Setup: as C18 (`scenes/studies/table4-1-re5.toml`, `table4-1-re10.toml`: the default
//! die-swell scene at 100 × 13, v = 5 and 10 m/s by the start-up controller, Ψ1 = −De μH/v,
//! Ψ2 = 0.1Ψ1, run to steady swell).
//!
//! Parameters: the De values both sweeps hold within the thesis's common range, De = 0, 0.02,
//! 0.1, 0.2, 0.3.
//!
//! Acceptance: classified. Metric: min over those De, where both members reach steady swell,
//! of S(Re = 10) − S(Re = 5), S the mean swell ratio; reproduced when it is ≥ the trend margin
//! 0.15 (`common::SWELL_TREND_MARGIN`, at least three times the run-to-run noise, C27), not
//! reproduced otherwise; −1 when no De has both members steady. Every member must have run
//! (an errored run is no evidence; the check fails).
//! Slow (shares the Table 4-1 sweeps with C18 and C20):
//! `cargo test --release --test verification -- --ignored C18 C19 C20`.

use crate::common::{require_ran, table4_1, SWELL_TREND_MARGIN};
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let [(_, re5, top5), (_, re10, _)] = table4_1();
    let mut lines = vec![];
    let mut metric = f64::INFINITY;
    for low in re5.iter().filter(|m| m.deborah() <= top5 + 1e-9) {
        let Some(high) = re10
            .iter()
            .find(|m| (m.deborah() - low.deborah()).abs() < 1e-9)
        else {
            continue;
        };
        if low.steady() && high.steady() {
            let d = high.mean_swell - low.mean_swell;
            metric = metric.min(d);
            lines.push(format!(
                "De = {:.2}: S(Re 10) {:.4} − S(Re 5) {:.4} = {d:+.4}",
                low.deborah(),
                high.mean_swell,
                low.mean_swell
            ));
        } else {
            lines.push(format!(
                "De = {:.2}: not compared (steady: Re 5 {}, Re 10 {})",
                low.deborah(),
                low.steady(),
                high.steady()
            ));
        }
    }
    if !metric.is_finite() {
        metric = -1.0;
    }
    let mut m = Measurement::classify_at_least(metric, SWELL_TREND_MARGIN);
    require_ran(&mut m, &re5);
    require_ran(&mut m, &re10);
    for l in lines {
        m.detail(l);
    }
    m
}
