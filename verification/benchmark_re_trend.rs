//! # C33 — the benchmark die's swell falls with the Reynolds number
//!
//! Source: issue target "swell falling monotonically with Re" (planar Newtonian extrudate
//! swell is largest in creeping flow, about 1.19 without surface tension, and falls as inertia
//! grows; the published computations put it near 1.0 at Re ≈ 10).
//!
//! Goal: test the trend on the benchmark die at the level the register affords, by WSPH, the
//! solver whose ladder converges (C28's note).
//!
//! Setup: study `scenes/studies/benchmark-re.toml`: the benchmark die (die 5 H, extrudate 10 H,
//! Newtonian, ρ = 1000 kg/m³, U = 1 m/s; full-stress viscous term, δ-SPH δ = 0.1, shifting A = 4,
//! the scene's step cfl = 0.375) at ny = 10 (dx = 1 mm, h = 1.6 mm), η = 100, 10, 2, 1 Pa s for
//! Re = ρUH/η = 0.1, 1, 5, 10. Re ≤ 1 from rest to 0.15 s (Re = 1 is C28's full-stress member,
//! shared through the run cache); Re = 5 and 10 from the developed profile to 0.3 s (their swell
//! oscillates with a period of 20–40 ms, so they run longer).
//!
//! Parameters: S = `swell_ratio.final.mean`, the smoothed swell at the nine plateau stations
//! 4–8 H past the exit averaged over the last 20 ms window, then over the stations.
//!
//! Acceptance: classified. Metric: the smallest drop `S(Re_k) − S(Re_{k+1})` between neighbouring
//! Re; reproduced when it is at least 0.01: a drop must exceed every plateau spread of these
//! members (0.003–0.010, measured) and the time-step error of the scene's step (at most 0.25 %,
//! verification/STUDIES.md, "The benchmark die's time step"), so that a fall is not the plateau's
//! scatter. Every member must run to its end with all nine stations; a negative control (the
//! Re = 0.1 member unstable) fails. Slow (about 8 minutes on one thread, most of it the Re = 0.1
//! member at the viscous bound): `cargo test --release --test verification -- --ignored C33`.

use crate::common::{final_swells, require_final_swells, study_with_unstable_control, StudyMember};
use crate::harness::Measurement;

/// The members, in increasing Re.
const RE: [(&str, f64); 4] = [
    ("re-0.1", 0.1),
    ("re-1", 1.0),
    ("re-5", 5.0),
    ("re-10", 10.0),
];

fn measure(members: &[StudyMember]) -> Measurement {
    let labels = RE.map(|(label, _)| label);
    let swell = final_swells(members, &labels);
    // NaN (a member without a final swell) makes the metric NaN, which no threshold accepts.
    let drops: Vec<f64> = swell.windows(2).map(|w| w[0].0 - w[1].0).collect();
    let metric = drops.iter().fold(f64::INFINITY, |a, &d| {
        if a.is_nan() || d.is_nan() {
            f64::NAN
        } else {
            a.min(d)
        }
    });
    let mut m = Measurement::classify_at_least(metric, 0.01);
    require_final_swells(&mut m, members, &labels, &swell);
    m.detail(format!(
        "drops between neighbouring Re: {}",
        drops
            .iter()
            .map(|d| format!("{d:+.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    for x in members {
        m.detail(x.line());
    }
    m
}

pub fn check() -> Measurement {
    study_with_unstable_control("benchmark-re", "re-0.1", measure, "the Re = 0.1 member")
}
