//! # C16 — Ψ1 < 0 swells, Ψ1 > 0 contracts
//!
//! Source: thesis §4.4.3, figs. 4-9 and 4-10 (Ψ1 = ∓4e-3 at about 9 m/s: swelling with T_xx > 0
//! and N1 > 0; contraction with T_xx < 0, which needed a far larger body force there); physics.md
//! §6.2 (inconsistency 2: the thesis's forces do not match its velocities, so the velocity is set
//! by the controller here).
//!
//! Goal: run the study `scenes/studies/swell-vs-contraction.toml` and classify the claim.
//!
//! Setup: the default die-swell scene (100 × 13, run to steady swell, at most `time.t_max` = 0.1 s) with
//! `forcing.target_velocity = 9` and Ψ1 = −4e-3 (member `psi1-neg`) or +4e-3 (`psi1-pos`), Ψ2 =
//! 0.1Ψ1; both members run in parallel.
//!
//! Parameters: De = |Ψ1| v/(μH) = 0.36, Re = 9.
//!
//! Acceptance: classified, not tuned. Metric: min(S₋ − 1, 1 − S₊), with S the steady mean swell
//! ratios; reproduced when it is ≥ the trend margin 0.15 (at least three times the
//! run-to-run noise of a mean swell, C27, `common::SWELL_TREND_MARGIN`), not reproduced otherwise.
//! A member that does not reach steady swell cannot reproduce its half: the status is then not
//! reproduced, and the metric uses the mean swell it measured over its last 5 ms before it
//! stopped (`StudyMember::measured_swell`), so that the register holds what both members
//! measured (the swelling half included). Both members must have run (an errored run fails).
//! Slow (two full die runs): `cargo test --release --test verification -- --include-ignored C16`.

use crate::common::{not_steady_not_reproduced, require_ran, study, SWELL_TREND_MARGIN};
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let members = study("swell-vs-contraction");
    let (neg, pos) = (&members[0], &members[1]);
    let (s_neg, s_pos) = (neg.measured_swell(), pos.measured_swell());
    // NaN (a member that measured nothing) stays NaN: `f64::min` would drop it.
    let metric = if (s_neg + s_pos).is_nan() {
        f64::NAN
    } else {
        (s_neg - 1.0).min(1.0 - s_pos)
    };
    let mut m = Measurement::classify_at_least(metric, SWELL_TREND_MARGIN);
    not_steady_not_reproduced(&mut m, &members);
    require_ran(&mut m, &members);
    m.detail(format!(
        "swelling half S(Ψ1 < 0) − 1 = {:+.4}; contraction half 1 − S(Ψ1 > 0) = {:+.4}",
        s_neg - 1.0,
        1.0 - s_pos
    ));
    for member in &members {
        m.detail(member.line());
    }
    m
}
