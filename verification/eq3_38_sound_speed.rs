//! # C23 — the sound-speed rule keeps the density variation near 1 %
//!
//! Source: thesis §3.5, eq. (3.38) (Morris's rule with δ = Δρ/ρ0 = 0.01 and multiplier 4);
//! physics.md §5.1.
//!
//! Goal: with c² = 4 max(v²/δ, μv/(ρ0 δ L0), F L0/δ), the density of every fluid particle stays
//! within δ = 1 % of ρ0 throughout a run.
//!
//! Setup: the two channel benchmarks as run for C10 (Newtonian Poiseuille, thesis set-up) and C11
//! (second-order channel, 150 × 17); `summary.json`'s `max_density_deviation` is the largest
//! |ρ − ρ0|/ρ0 over fluid particles and all steps.
//!
//! Parameters: δ = 0.01, multiplier 4 on c² (c = 8.94e-3 m/s and 113 m/s).
//!
//! Acceptance: max |ρ − ρ0|/ρ0 ≤ δ = 0.01 in both runs (the rule's design target). In periodic
//! channels no pressure gradient drives the flow, so the variation is expected far below δ; the
//! die-swell scene (with its exit pressure field) is the real test and is registered with it.

use crate::common::scene_run;
use crate::harness::Measurement;
use swellsph::register::Status;

pub fn check() -> Measurement {
    let pois = scene_run("poiseuille-quintic", "poiseuille-newtonian", &[]);
    let chan = crate::fig4_5_second_order_channel::coarse_run();
    let (a, b) = (
        pois.summary.max_density_deviation,
        chan.summary.max_density_deviation,
    );
    let mut m = Measurement::at_most(a.max(b), 0.01, Status::Reproduced);
    m.detail(format!(
        "Poiseuille: c = {:.3e} m/s, max |ρ − ρ0|/ρ0 = {a:.2e}",
        pois.summary.sound_speed
    ));
    m.detail(format!(
        "second-order channel: c = {:.3e} m/s, max |ρ − ρ0|/ρ0 = {b:.2e}",
        chan.summary.sound_speed
    ));
    m
}
