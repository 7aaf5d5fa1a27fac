//! # C15 — the stress-divergence Cases 1–4
//!
//! Source: thesis §4.4.2 (Cases 1 and 2 become unstable, especially outside the die; Cases 3 and
//! 4 are stable at De = 0.0952, v = 3.4 m/s, Ψ1 = −2.8e-3; Case 4 is unstable above that De and
//! "does not produce the correct fields"; Case 3 is used for all results); physics.md §5.1.
//!
//! Goal: run the study `scenes/studies/cases.toml` and classify each of the five statements.
//!
//! Setup: the default die-swell scene (100 × 13, run to steady swell, at most `time.t_max` =
//! 0.1 s) with `solver.stress_divergence` = 1, 2, 3, 4 at v = 3.4 m/s, Ψ1 = −2.8e-3, and Case 4
//! at the default De = 0.272 (v = 6.8 m/s, Ψ1 = −4e-3); the members run in parallel.
//!
//! Parameters: De = 0.0952, Re = 3.4 (and De = 0.272, Re = 6.8 for the last member).
//!
//! Acceptance: classified. "Unstable" means the run stopped on the instability guard (status
//! `unstable`); "stable" means it did not (steady, or still running at t_max). Metric: the
//! fraction of the five statements (Case 1 unstable, Case 2 unstable, Case 3 stable, Case 4
//! stable, Case 4 unstable at De = 0.272) that hold; reproduced only when all hold (≥ 1), not
//! reproduced otherwise. A member whose run errored is neither stable nor unstable: the check
//! fails (it requires every member to have run), and a negative control shows that it does
//! (Case 3 turned into an errored run). Default suite (five die runs, the longest Case 3 to
//! steady swell at 45 ms).

use crate::common::{classify_statements, require_ran, spoiled_fails, study, StudyMember};
use crate::harness::Measurement;

/// The classification of the five statements over the study's members.
fn measure(members: &[StudyMember]) -> Measurement {
    let unstable = |k: usize| members[k].unstable();
    let stable = |k: usize| members[k].survived();
    let statements = [
        ("Case 1 unstable at De = 0.0952", unstable(0)),
        ("Case 2 unstable at De = 0.0952", unstable(1)),
        ("Case 3 stable at De = 0.0952", stable(2)),
        ("Case 4 stable at De = 0.0952", stable(3)),
        ("Case 4 unstable at De = 0.272", unstable(4)),
    ];
    let mut m = classify_statements(
        statements
            .iter()
            .map(|(what, ok)| (what.to_string(), *ok))
            .collect(),
    );
    require_ran(&mut m, members);
    for member in members {
        m.detail(member.line());
    }
    m
}

pub fn check() -> Measurement {
    let members = study("cases");
    let mut m = measure(&members);
    let control = spoiled_fails(&members, 2, StudyMember::as_errored, measure, &m);
    m.require(
        control,
        "negative control: the same study with Case 3 errored fails",
    );
    m
}
