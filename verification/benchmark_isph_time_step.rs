//! # C36 — ISPH's benchmark-die swell converges as the time step falls
//!
//! Source: issue target "WSPH and ISPH within 1 % of each other at every Re at the finest level";
//! a comparison at a level needs each solver's swell converged in its time step first. A
//! consistent time discretisation of order p changes its result by a factor 2^−p less with each
//! halving of the step; ISPH's projection is first order in Δt (Cummins & Rudman 1999).
//!
//! Goal: test whether the ISPH ladder rows at Re ≥ 5, run at the scene's step, are converged in
//! time (verification/STUDIES.md, "ISPH's time step at Re = 10").
//!
//! Setup: study `scenes/studies/benchmark-isph-time-step.toml`: the benchmark die (die 5 H,
//! extrudate 10 H, Newtonian, ρ = 1000 kg/m³, η = 1 Pa s, U = 1 m/s, Re = 10; full-stress viscous
//! term with the surface pressure μ n·(L + Lᵀ)·n, shifting A = 4, no XSPH), ISPH with the
//! density-invariance source α = 0.1, ny = 10 (dx = 1 mm, h = 1.6 mm), from the developed profile
//! to 0.3 s, at the scene's step Δt = isph_cfl h/v = 1.8667e-4 s, at Δt/2 and at Δt/4.
//!
//! Parameters: S = `swell_ratio.final.mean`, the smoothed swell at the nine plateau stations
//! 4–8 H past the exit averaged over the last 20 ms window, then over the stations.
//!
//! Acceptance: metric q = |S(Δt/4) − S(Δt/2)| / |S(Δt/2) − S(Δt)|, at most 1: the swell's change
//! must shrink as the step halves (0.5 for a first-order scheme in its asymptotic range); a ratio
//! above 1 means the swell moves further from its last value with each halving, so it has no limit
//! the three steps approach. The members' plateau spreads (0.007–0.033, measured) are below the
//! differences measured (0.034–0.048), so the ratio is not the plateau's scatter. Every member must
//! run to t_end with all nine stations; a negative control (the Δt/4 member unstable) fails.
//! Classified: reproduced when q ≤ 1. Default suite (170 s on two cores beside another run, most
//! of it the Δt/4 member). `cargo test --release --test verification -- C36`.

use crate::common::{final_swells, require_final_swells, study_with_unstable_control, StudyMember};
use crate::harness::Measurement;

/// The members, in decreasing step.
const LABELS: [&str; 3] = ["dt", "dt-half", "dt-quarter"];

fn measure(members: &[StudyMember]) -> Measurement {
    let swell = final_swells(members, &LABELS);
    let (s1, s2, s4) = (swell[0].0, swell[1].0, swell[2].0);
    // NaN (a member without a final swell) makes the metric NaN, which no threshold accepts.
    let q = (s4 - s2).abs() / (s2 - s1).abs();
    let mut m = Measurement::classify_at_most(q, 1.0);
    require_final_swells(&mut m, members, &LABELS, &swell);
    m.detail(format!(
        "S(Δt) − S(Δt/2) = {:+.4}, S(Δt/2) − S(Δt/4) = {:+.4}",
        s1 - s2,
        s2 - s4
    ));
    for x in members {
        m.detail(x.line());
    }
    m
}

pub fn check() -> Measurement {
    study_with_unstable_control(
        "benchmark-isph-time-step",
        "dt-quarter",
        measure,
        "the Δt/4 member",
    )
}
