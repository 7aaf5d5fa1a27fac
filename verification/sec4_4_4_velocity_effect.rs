//! # C17 — a higher extrusion velocity gives more swell
//!
//! Source: thesis §4.4.4, figs. 4-11 and 4-12 (Ψ1 = −4e-3: v = 2 m/s, De = 0.08, smaller swell;
//! v = 10 m/s, De = 0.4, larger swell); physics.md §6.2.
//!
//! Goal: run the study `scenes/studies/velocity-effect.toml` and classify the claim.
//!
//! Setup: the default die-swell scene (100 × 13, run to steady swell, at most `time.t_max` = 0.1 s), Ψ1 = −4e-3, Ψ2 = 0.1Ψ1,
//! `forcing.target_velocity` = 2 (member `v2`) and 10 (`v10`), in parallel.
//!
//! Parameters: De = 0.08 and 0.4, Re = 2 and 10.
//!
//! Acceptance: classified, not tuned. Metric S(10 m/s) − S(2 m/s), the steady mean swell ratios;
//! reproduced when it is ≥ the trend margin 0.15 (at least three times the run-to-run noise, C27,
//! `common::SWELL_TREND_MARGIN`), not reproduced otherwise; a member without steady swell
//! cannot reproduce it (status not reproduced; the metric then uses the mean swell over its last
//! 5 ms, `StudyMember::measured_swell`). Both members must have run (an errored run fails).
//! Slow: `cargo test --release --test verification -- --include-ignored C17`.

use crate::common::{not_steady_not_reproduced, require_ran, study, SWELL_TREND_MARGIN};
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let members = study("velocity-effect");
    let (low, high) = (&members[0], &members[1]);
    let metric = high.measured_swell() - low.measured_swell();
    let mut m = Measurement::classify_at_least(metric, SWELL_TREND_MARGIN);
    not_steady_not_reproduced(&mut m, &members);
    require_ran(&mut m, &members);
    for member in &members {
        m.detail(member.line());
    }
    m
}
