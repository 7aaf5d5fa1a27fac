//! # C34 — δ-SPH's Molteni–Colagrossi pair term lowers the creeping-flow swell
//!
//! Source: the density diffusion of δ-SPH, `δ h c Σ_j V_j ψ_ij·∇W_ij`, in the form of Molteni &
//! Colagrossi (2009), `ψ_ij = 2(ρ_j − ρ_i) x_ji/|x_ij|²` (the Laplacian of ρ), and of Antuono et
//! al. (2010), which subtracts the renormalised density gradients `⟨∇ρ⟩^L_i + ⟨∇ρ⟩^L_j`
//! ([`swellsph::methods::DensityDiffusionForm`]). Where a free surface truncates the support the
//! first does not vanish for a linear density field and the second does
//! (`tests/integration/wsph_options.rs`); its strength ∝ δ h c, and at Re = 0.1 the benchmark die's sound
//! speed from (3.38) is 77 m/s, 2.5 times Re = 1's. Planar Newtonian swell is largest in
//! creeping flow (about 1.19), so a method term that lowers it there biases the Re trend (C33).
//!
//! Goal: measure what the pair term does to the creeping-flow swell, all else equal.
//!
//! Setup: study `scenes/studies/benchmark-diffusion.toml`: the benchmark die (die 5 H, extrudate
//! 10 H, Newtonian, ρ = 1000 kg/m³, η = 100 Pa s, U = 1 m/s: Re = 0.1; WSPH with the full-stress
//! viscous term, δ = 0.1, shifting A = 4, cfl = 0.375, the implicit viscous step by BiCGSTAB) at
//! ny = 10 (dx = 1 mm, h = 1.6 mm), from rest to 0.15 s, with each pair term.
//!
//! Parameters: S = `swell_ratio.final.mean`, the smoothed swell at the nine plateau stations
//! 4–8 H past the exit averaged over the last 20 ms window, then over the stations.
//!
//! Acceptance: classified. Metric S(Antuono) − S(Molteni–Colagrossi); reproduced when it is at
//! least 0.01: more than the members' plateau spreads (0.005–0.009, measured), the scene's
//! time-step error (at most 0.25 %, STUDIES.md) and the rounding sensitivity of the die (0.04 %,
//! the LU and BiCGSTAB Helmholtz solves, STUDIES.md), so that the difference is the pair term's.
//! Both members must run to t_end with every plateau station; a negative control (the Antuono
//! member unstable) fails. Slow (about 10 minutes on one thread, the two members in parallel on
//! two): `cargo test --release --test verification -- --ignored C34`.

use crate::common::{final_swell_pair, study_with_unstable_control, StudyMember};
use crate::harness::Measurement;

/// S(Antuono) − S(Molteni–Colagrossi) at Re = 0.1, both having run to their end with the whole
/// plateau measured.
fn measure(members: &[StudyMember]) -> Measurement {
    final_swell_pair(members, ("molteni-colagrossi", "antuono"), |mc, a| {
        Measurement::classify_at_least(a - mc, 0.01)
    })
    .0
}

pub fn check() -> Measurement {
    study_with_unstable_control(
        "benchmark-diffusion",
        "antuono",
        measure,
        "the Antuono member",
    )
}
