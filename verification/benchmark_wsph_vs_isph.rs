//! # C31 — WSPH and ISPH agree on the benchmark die's swell
//!
//! Source: the design card ("WSPH vs ISPH swell ratios within tolerance"); issue target "WSPH and
//! ISPH within 1 % of each other". C22 asks the same of the thesis's die and fluid; this claim asks
//! it where both solvers run to steady swell: the benchmark die with a Newtonian fluid.
//!
//! Goal: measure the gap between the two solvers' final smoothed swell at the level the default
//! suite affords.
//!
//! Setup: study `scenes/studies/benchmark-solvers.toml`: the benchmark die (die 5 H, extrudate
//! 10 H, Newtonian, ρ = 1000 kg/m³, η = 10 Pa s, U = 1 m/s, Re = 1; full-stress viscous term,
//! shifting A = 4, no XSPH) at ny = 10 (dx = 1 mm, h = 1.6 mm) to t = 0.15 s; WSPH from rest with
//! δ-SPH density diffusion δ = 0.1 (the member of C28, shared through the run cache), ISPH with
//! the surface pressure μ n·(L + Lᵀ)·n and the density-invariance source α = 0.1 (C30), from the
//! developed profile (its start from rest rams the inlet; the start moves the steady swell by
//! 0.2 % for ISPH, 0.5 % for WSPH, measured).
//!
//! Parameters: S = `swell_ratio.final.mean`, the smoothed swell (the colour function's 1/2 level)
//! at the nine plateau stations 4–8 H past the exit averaged over the last steady window (20 ms),
//! then over the stations.
//!
//! Acceptance: metric |S_ISPH/S_WSPH − 1| at most 0.01 (the 1 %; the members' plateau
//! spreads are below 0.007, measured, so a gap beyond 1 % is not plateau noise). Both members must
//! run to t_end with every plateau station measured; a negative control (the ISPH member unstable)
//! fails. Classified: reproduced when the metric holds, not reproduced otherwise. The finer levels
//! (ny = 20: ISPH 1.202 against WSPH 1.168) are STUDIES.md's commentary, not this check's.
//! Default suite (the WSPH run is C28's; the ISPH run about 75 s). `cargo test --release --test
//! verification -- C31`.

use crate::common::{final_swell_pair, study_with_unstable_control, StudyMember};
use crate::harness::Measurement;

fn measure(members: &[StudyMember]) -> Measurement {
    let (mut m, s_w, s_i) = final_swell_pair(members, ("wsph", "isph"), |w, i| {
        Measurement::classify_at_most((i / w - 1.0).abs(), 0.01)
    });
    m.detail(format!("ISPH/WSPH − 1 = {:+.4}", s_i.0 / s_w.0 - 1.0));
    m
}

pub fn check() -> Measurement {
    study_with_unstable_control("benchmark-solvers", "isph", measure, "the ISPH member")
}
