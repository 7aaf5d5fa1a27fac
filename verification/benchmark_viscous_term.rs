//! # C28 — the free surface's viscous term decides planar die swell
//!
//! Source: the traction-free free surface of a Newtonian fluid, `(−pI + μ(L + Lᵀ))·n = 0`, and
//! planar Newtonian extrudate swell (about 1.19 in creeping flow, a little less at Re = 1). Where
//! the kernel's support is truncated at a free surface, the Laplacian (3.37) acts as a penalty on
//! `∂v/∂n` and imposes `∂v/∂n = 0` instead; `solver.viscous_term = "full-stress"` adds `∇·(μLᵀ)`
//! by the product form (3.18), whose truncation penalises `μLᵀ·n`, so that with the product-form
//! pressure gradient the surface is driven to zero traction ([`swellsph::methods::ViscousTerm`]).
//!
//! Goal: show on the benchmark die that the choice decides whether the extrudate swells at all.
//!
//! Setup: study `scenes/studies/viscous-term.toml`: the benchmark die (die 5 H, extrudate 10 H,
//! Newtonian, ρ = 1000 kg/m³, η = 10 Pa s, U = 1 m/s, Re = 1; WSPH with δ-SPH density diffusion
//! δ = 0.1 and particle shifting A = 4, which keep the particles regular) at ny = 10 (dx = 1 mm,
//! h = 1.6 mm) to t = 0.15 s, with the full-stress term and with the Laplacian alone.
//!
//! Parameters: S = `swell_ratio.final.mean`, the smoothed swell (the colour function's 1/2 level)
//! at each of the nine plateau stations 4, 4.5, … 8 H past the exit averaged over the samples of the
//! last steady window (`observers.steady_window`, 20 ms, before t_end), then over the stations.
//!
//! Acceptance: metric S(full-stress) − S(Laplacian) ≥ 0.1: the Laplacian must remove more than half
//! of the planar swell (0.19); the members' plateau spreads are below 0.005 (measured), and the runs
//! differ in the viscous term only. Both runs must run to t_end with every plateau station
//! measured; a negative control (the full-stress member unstable) fails. Default suite (two
//! ny = 10 runs, about 2 minutes each, in parallel). `cargo test --release --test verification -- C28`.

use crate::common::{final_swell_pair, study_with_unstable_control, StudyMember};
use crate::harness::Measurement;

/// S(full-stress) − S(Laplacian), both having run to their end with the whole plateau measured.
fn measure(members: &[StudyMember]) -> Measurement {
    final_swell_pair(members, ("full-stress", "laplacian"), |f, l| {
        Measurement::classify_at_least(f - l, 0.1)
    })
    .0
}

pub fn check() -> Measurement {
    study_with_unstable_control(
        "viscous-term",
        "full-stress",
        measure,
        "the full-stress member",
    )
}
