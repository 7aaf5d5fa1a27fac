//! # C18 — the swell ratio grows monotonically with De, at Re = 5 and at Re = 10
//!
//! Source: thesis §4.4.5, figs. 4-13 and 4-14, Table 4-1 ("the radius of the extrudate jet
//! increases monotonically as the value of De increases"; De = 0 … 0.3 at Re = 5 and 0 … 0.5
//! at Re = 10); physics.md §6.2 (the table's forces do not give its velocities with a correct
//! second-order fluid, inconsistency 1, so the velocity is set by the controller).
//!
//! Goal: run the studies `scenes/studies/table4-1-re5.toml` and `table4-1-re10.toml` and
//! classify the claim.
//!
//! Setup: the default die-swell scene (100 × 13, run to steady swell, at most `time.t_max` =
//! 0.1 s) with `forcing.target_velocity` = 5 or 10 m/s and Ψ1 = −De μH/v (Ψ2 = 0.1Ψ1) for the
//! table's De, plus members above the thesis's range that probe the stability bound (C20).
//!
//! Parameters: Re = 5: De = 0, 0.02, 0.1, 0.2, 0.3 (|Ψ1| = 0 … 6e-3 Pa s²); Re = 10: De = 0,
//! 0.02, 0.1 … 0.5 (|Ψ1| = 0 … 5e-3 Pa s²).
//!
//! Acceptance: classified, over the members in the thesis's De range that reach steady swell.
//! Four statements: at each Re, (a) no step from one De to the next lowers the mean swell by
//! more than the trend margin 0.15 (`common::SWELL_TREND_MARGIN`, at least three times the
//! run-to-run noise, C27), and (b) the mean swell at the largest steady De exceeds that at
//! De = 0 by at least the margin (growth, not noise). Fewer than two steady members at a Re
//! fail both of its statements. Metric: the fraction of the four that hold; reproduced only
//! when all do (≥ 1). Members in the range that do not reach steady swell are listed (C20
//! classifies them). Slow (the two Table 4-1 sweeps, shared with C19 and C20 in one process):
//! `cargo test --release --test verification -- --ignored C18 C19 C20`.

use crate::common::{classify_statements, require_ran, table4_1, SWELL_TREND_MARGIN};
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let mut statements = vec![];
    let mut lines = vec![];
    for (re, members, top) in table4_1() {
        let steady: Vec<(f64, f64)> = members
            .iter()
            .filter(|m| m.deborah() <= top + 1e-9 && m.steady())
            .map(|m| (m.deborah(), m.mean_swell))
            .collect();
        for m in members
            .iter()
            .filter(|m| m.deborah() <= top + 1e-9 && !m.steady())
        {
            lines.push(format!("Re = {re}: {} in range but not steady", m.label));
        }
        let enough = steady.len() >= 2 && steady[0].0 == 0.0;
        let worst_step = steady
            .windows(2)
            .map(|w| w[1].1 - w[0].1)
            .fold(f64::INFINITY, f64::min);
        let growth =
            steady.last().map_or(f64::NAN, |l| l.1) - steady.first().map_or(f64::NAN, |f| f.1);
        statements.push((
            format!("Re = {re}: no decrease beyond the margin (worst step {worst_step:+.4})"),
            enough && worst_step >= -SWELL_TREND_MARGIN,
        ));
        statements.push((
            format!(
                "Re = {re}: growth from De = 0 to De = {:.2} is at least the margin ({growth:+.4})",
                steady.last().map_or(f64::NAN, |l| l.0)
            ),
            enough && growth >= SWELL_TREND_MARGIN,
        ));
        lines.push(format!(
            "Re = {re}: steady mean swell by De: {}",
            steady
                .iter()
                .map(|(de, s)| format!("{de:.2} → {s:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let mut m = classify_statements(statements);
    for (_, members, _) in &table4_1() {
        require_ran(&mut m, members);
    }
    for l in lines {
        m.detail(l);
    }
    m
}
