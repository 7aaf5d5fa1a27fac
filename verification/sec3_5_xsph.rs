//! # C26 — XSPH with ε = 0.5 for the particle motion: its measured effect
//!
//! Source: thesis §3.5 (particles are moved with the XSPH velocity, ε = 0.5, in both solvers);
//! physics.md §5.1.
//!
//! Goal: measure what XSPH does to the die-swell answer: the default scene with ε = 0.5 (thesis)
//! and with ε = 0 (particles move with their velocity), study `scenes/studies/xsph.toml`.
//!
//! Setup: the default die-swell scene (100 × 13, run to steady swell, at most `time.t_max` = 0.1 s), the two members in
//! parallel. At h = 0.32 H the XSPH average spans most of the die, so it moves the core
//! particles markedly slower than their velocity (up to 13 %, measured at the inlet).
//!
//! Parameters: ε = 0.5 and 0; everything else the default.
//!
//! Acceptance: classified. Metric |S(0.5)/S(0) − 1| on the steady mean swell; the claim (XSPH is
//! a smoothing of the motion that leaves the answer alone) is reproduced when it is ≤ 0.05, the
//! accuracy goal of C22a, and not reproduced otherwise; a member without steady swell cannot
//! reproduce it (status not reproduced; the metric then uses the mean swell over its last 5 ms,
//! `StudyMember::measured_swell`). Both members must have run (an errored run fails). WSPH only.
//! Default suite (the ε = 0.5 member is the default die, shared with C22 and C23).

use crate::common::{not_steady_not_reproduced, require_ran, study};
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let members = study("xsph");
    let (with, without) = (&members[0], &members[1]);
    let metric = (with.measured_swell() / without.measured_swell() - 1.0).abs();
    let mut m = Measurement::classify_at_most(metric, 0.05);
    not_steady_not_reproduced(&mut m, &members);
    require_ran(&mut m, &members);
    for member in &members {
        m.detail(member.line());
    }
    m
}
