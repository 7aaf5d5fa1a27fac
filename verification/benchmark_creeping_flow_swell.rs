//! # C35 — the benchmark die's creeping-flow swell, extrapolated to the continuum, is 1.19
//!
//! Source: issue target "the extrapolated creeping-flow (Re = 0.1) swell within 1 % of 1.19":
//! planar Newtonian extrudate swell without surface tension in creeping flow, 1.19 (published
//! computations 1.184–1.200, e.g. Tanner's finite elements and the spectral results after
//! him).
//!
//! Goal: the number users come for, with an error bar: refine the benchmark die on its isotropic
//! lattice, take the observed order from three levels and extrapolate (Richardson), and compare
//! the continuum value with the reference.
//!
//! Setup: study `scenes/studies/benchmark-creeping.toml`: the benchmark die (die 5 H, extrudate
//! 10 H, Newtonian, ρ = 1000 kg/m³, η = 100 Pa s, U = 1 m/s: Re = ρUH/η = 0.1; WSPH with the
//! full-stress viscous term, δ-SPH δ = 0.1 with Antuono's pair term, shifting A = 4, cfl 0.375,
//! the implicit viscous step by BiCGSTAB) at ny = 10, 20, 40 (dx = 1, 0.5, 0.25 mm;
//! h = 1.6 dx), each from rest to 0.15 s.
//!
//! Parameters: S_n = `swell_ratio.final.mean` of level ny = n (the smoothed swell at the nine
//! plateau stations 4–8 H past the exit averaged over the last 20 ms, then over the stations).
//! With q = (S_20 − S_10)/(S_40 − S_20) > 1 (monotone convergence), the observed order is
//! p = ln q/ln 2, the extrapolated swell S_∞ = S_40 + (S_40 − S_20)/(q − 1) and its uncertainty
//! Roache's grid-convergence index 1.25 |S_40 − S_20|/(q − 1) (`richardson`, shared with the
//! figures and `swellsph ladder`).
//!
//! Acceptance: classified. Metric |S_∞ − 1.19|/1.19; reproduced when at most 0.01, the issue's
//! target (the spread of the published computations, 1.184–1.200, is ±0.7 % about 1.19).
//! Every member must run to t_end with all nine stations, and the ladder must converge
//! monotonically (otherwise there is no S_∞ and the metric is NaN, which fails); a negative
//! control (the finest member unstable) fails. Slow (the ny = 40 member, 78 960 steps, is about
//! three hours on two threads, measured 2026-12-21; STUDIES.md): `cargo test --release --test
//! verification -- --ignored C35`.

use crate::common::{final_swells, require_final_swells, study_with_unstable_control, StudyMember};
use crate::harness::Measurement;
use crate::richardson::richardson;

/// The levels, coarse to fine (refinement ratio 2).
const LEVELS: [&str; 3] = ["ny-10", "ny-20", "ny-40"];

/// Planar Newtonian creeping-flow swell without surface tension.
const REFERENCE: f64 = 1.19;

fn measure(members: &[StudyMember]) -> Measurement {
    let swell = final_swells(members, &LEVELS);
    let x = richardson([swell[0].0, swell[1].0, swell[2].0], 2.0);
    let metric = x.map_or(f64::NAN, |x| (x.extrapolated - REFERENCE).abs() / REFERENCE);
    let mut m = Measurement::classify_at_most(metric, 0.01);
    require_final_swells(&mut m, members, &LEVELS, &swell);
    m.require(
        x.is_some(),
        "the ladder converges monotonically (q = (S_20 − S_10)/(S_40 − S_20) > 1)",
    );
    if let Some(x) = x {
        m.detail(format!(
            "observed order {:.2} (q = {:.3}); extrapolated swell {:.4} ± {:.4} (GCI, safety factor 1.25) against {REFERENCE}",
            x.order, x.ratio, x.extrapolated, x.gci
        ));
    }
    for x in members {
        m.detail(x.line());
    }
    m
}

pub fn check() -> Measurement {
    study_with_unstable_control("benchmark-creeping", "ny-40", measure, "the ny = 40 member")
}
