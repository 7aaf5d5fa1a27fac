//! # C25 — the body forces of Table 4-1 and the velocities they give
//!
//! Source: thesis Table 4-1 (body force F_B for v = 5 and 10 m/s at each De); physics.md §6.2,
//! inconsistency 1: for De > 0 the thesis needs up to 5× less force than Poiseuille for the same
//! v, whereas the rectilinear die flow of a second-order fluid is the Newtonian one (§3.7), so a
//! correct implementation should need the same force per unit velocity at every De.
//!
//! Goal: apply the thesis's forces without the controller and measure the centreline velocities;
//! show which of the two is true: the thesis's pairs, or velocity ∝ force independent of De.
//!
//! Setup: study `scenes/studies/table4-1-forces.toml`: the default die-swell scene (100 × 13)
//! with `forcing.target_velocity = 0`, the thesis's F_B and Ψ1 = −De μH/v for the row's v, run for
//! a fixed 10 ms (the die flow develops in a few τ = H²/(π²ν) = 1 ms); the centreline velocity
//! at x = 0.185 m averaged over the last 5 ms. All twelve members run in parallel.
//!
//! Parameters: Re = 5: F = 4100, 3870, 2780, 1710, 1245 N/kg at De = 0, 0.02, 0.1, 0.2, 0.3;
//! Re = 10: F = 8170, 7410, 5670, 3720, 2578, 1950, 1549 at De = 0 … 0.5.
//!
//! Acceptance: the check measures, for each De > 0 member, the velocity per unit force relative
//! to the De = 0 member of the same Re, (v/F)/(v₀/F₀). Metric: the largest |(v/F)/(v₀/F₀) − 1|;
//! the thesis's pairs are refuted when it is ≤ 5 % (velocity ∝ force at every De; 5 % covers the
//! exit's effect at the station, which changes with the extrudate, measured 2.5 %), and the check
//! also requires the thesis's stated v to be more than 20 % off our velocity for every De ≥ 0.1
//! member (the thesis's v/v_P there is 1.4–5.2). A member that goes unstable fails the check.
//! Slow (twelve 10 ms die runs): `cargo test --release --test verification -- --include-ignored C25`.

use crate::common::study;
use crate::harness::Measurement;
use swellsph::register::Status;

pub fn check() -> Measurement {
    let members = study("table4-1-forces");
    // (label, Re, De, F) in file order: re5-de0 … re5-de0.3, re10-de0 … re10-de0.5.
    let rows: Vec<(f64, f64, f64)> = [
        (5.0, 0.0, 4100.0),
        (5.0, 0.02, 3870.0),
        (5.0, 0.1, 2780.0),
        (5.0, 0.2, 1710.0),
        (5.0, 0.3, 1245.0),
        (10.0, 0.0, 8170.0),
        (10.0, 0.02, 7410.0),
        (10.0, 0.1, 5670.0),
        (10.0, 0.2, 3720.0),
        (10.0, 0.3, 2578.0),
        (10.0, 0.4, 1950.0),
        (10.0, 0.5, 1549.0),
    ]
    .to_vec();
    assert_eq!(
        rows.len(),
        members.len(),
        "the study has one member per row"
    );
    let v = |k: usize| {
        members[k]
            .summary
            .as_ref()
            .filter(|s| s.status == "ok")
            .map_or(f64::NAN, |s| s.centerline_velocity)
    };
    let mut worst: f64 = 0.0;
    let mut thesis_far = true;
    let mut details = vec![];
    for (k, &(re, de, f)) in rows.iter().enumerate() {
        let k0 = if re == 5.0 { 0 } else { 5 };
        let (v0, f0) = (v(k0), rows[k0].2);
        let per_force = (v(k) / f) / (v0 / f0);
        if de > 0.0 {
            worst = worst.max((per_force - 1.0).abs());
            if de >= 0.1 {
                thesis_far &= (re / v(k) - 1.0).abs() > 0.2;
            }
        }
        details.push(format!(
            "Re {re:>2}, De {de:<4}: F = {f:>6.0} N/kg → v_c = {:.3} m/s (thesis {re} m/s); (v/F)/(v0/F0) = {per_force:.4}",
            v(k)
        ));
    }
    let mut m = Measurement::at_most(
        if worst.is_finite() {
            worst
        } else {
            f64::INFINITY
        },
        0.05,
        Status::Refuted,
    );
    m.require(
        members.iter().all(|s| s.error.is_none()),
        "every member ran stably",
    );
    m.require(
        thesis_far,
        "for De ≥ 0.1 the thesis's stated velocity is more than 20 % off the measured one",
    );
    for d in details {
        m.detail(d);
    }
    m
}
