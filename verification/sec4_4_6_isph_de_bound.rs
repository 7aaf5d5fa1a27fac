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

use crate::common::{
    bound_line, require_ran, spoiled_fails, stability_bound, study, table4_1, StudyMember,
};
use crate::harness::Measurement;

/// The classification over `(Re, ISPH members, WSPH members)` at the two Re.
fn measure(pairs: &[(f64, &[StudyMember], &[StudyMember])]) -> Measurement {
    let mut metric = f64::INFINITY;
    let mut lines = vec![];
    for &(re, members, wsph_members) in pairs {
        let (ours, failing) = stability_bound(members);
        let (wsph, _) = stability_bound(wsph_members);
        // NaN (an errored member) stays NaN: `f64::min` would drop it.
        metric = if (ours - wsph).is_nan() {
            f64::NAN
        } else {
            metric.min(ours - wsph)
        };
        lines.push(format!(
            "ISPH {} (WSPH: {wsph:.2})",
            bound_line(re, ours, failing)
        ));
        for member in members {
            lines.push(format!("ISPH Re = {re}: {}", member.line()));
        }
    }
    let mut m = Measurement::classify_at_least(metric, 0.01);
    for &(_, members, wsph_members) in pairs {
        require_ran(&mut m, members);
        require_ran(&mut m, wsph_members);
    }
    for l in lines {
        m.detail(l);
    }
    m
}

pub fn check() -> Measurement {
    let i5 = study("isph-de-bound-re5");
    let i10 = study("isph-de-bound-re10");
    let [(_, w5, _), (_, w10, _)] = table4_1();
    let mut m = measure(&[(5.0, &i5, &w5), (10.0, &i10, &w10)]);
    // Negative control: the last stable ISPH member before the Re = 5 bound, errored.
    let k = i5
        .iter()
        .position(|x| !x.survived())
        .unwrap_or(i5.len())
        .max(1)
        - 1;
    let control = spoiled_fails(
        &i5,
        k,
        StudyMember::as_errored,
        |spoiled| measure(&[(5.0, spoiled, &w5), (10.0, &i10, &w10)]),
        &m,
    );
    m.require(
        control,
        format!(
            "negative control: the ISPH Re = 5 sweep with {} errored fails",
            i5[k].label
        ),
    );
    m
}
