//! # C21 — ISPH reaches higher De than WSPH
//!
//! Source: thesis §4.4.6 (ISPH results called "preliminary"; the thesis suggests the projection
//! reaches higher Deborah numbers than WSPH's bounds of §4.4.5, 0.3 at Re = 5 and 0.5 at
//! Re = 10); physics.md §3.8 (the lagged Ψ1 term's short-wave bound depends on |Ψ1|, ρ and h,
//! not on the solver, so a higher ISPH bound is not to be expected from the model alone).
//!
//! Goal: measure the largest De at which the ISPH die runs stably at Re = 5 and Re = 10, and
//! compare it with the WSPH bound measured by C20 on the same die.
//!
//! Setup: `scenes/studies/isph-de-bound-re5.toml` (De = 0, 0.02, 0.05, 0.1, 0.2, 0.3) and
//! `isph-de-bound-re10.toml` (De = 0 … 0.3, 0.5): the default die-swell scene with
//! `solver.kind = "isph"`, the controller at 5 or 10 m/s, Ψ1 = −De μH/v, Ψ2 = 0.1Ψ1, run to
//! steady swell or `time.t_max` = 0.1 s. WSPH: the Table 4-1 sweeps of C18–C20. A bound is the
//! largest De below a sweep's first member stopped by the instability guard (as in C20).
//!
//! Parameters: 100 × 13, quintic, h = 1.6 dx; ISPH dt = 0.175 h/v (or the viscous bound).
//!
//! Acceptance: classified. Metric: min over the two Re of (ISPH bound − WSPH bound). Reproduced
//! when it is ≥ 0.01 at both Re: the bounds are sweep points, so any higher ISPH bound is at
//! least one step (0.02 or more) higher, and 0.01 separates "higher" from "equal" without
//! depending on the grid. Slow (the two ISPH sweeps, plus the Table 4-1 sweeps when not already
//! run in the same process): `cargo test --release --test verification -- --ignored C21`.

use crate::common::{bound_line, stability_bound, study, table4_1};
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let isph = [
        (5.0, study("isph-de-bound-re5")),
        (10.0, study("isph-de-bound-re10")),
    ];
    let mut metric = f64::INFINITY;
    let mut lines = vec![];
    for ((re, members), (_, wsph_members, _)) in isph.iter().zip(table4_1()) {
        let (ours, failing) = stability_bound(members);
        let (wsph, _) = stability_bound(&wsph_members);
        metric = metric.min(ours - wsph);
        lines.push(format!(
            "ISPH {} (WSPH: {wsph:.2})",
            bound_line(*re, ours, failing)
        ));
        for member in members {
            lines.push(format!("ISPH Re = {re}: {}", member.line()));
        }
    }
    let mut m = Measurement::classify_at_least(metric, 0.01);
    for l in lines {
        m.detail(l);
    }
    m
}
