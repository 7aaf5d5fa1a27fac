//! # C23 — the sound-speed rule keeps the density variation near 1 %
//!
//! Source: thesis §3.5, eq. (3.38) (Morris's rule with δ = Δρ/ρ0 = 0.01 and multiplier 4);
//! physics.md §5.1.
//!
//! Goal: with c² = 4 max(v²/δ, μv/(ρ0 δ L0), F L0/δ), the density of every fluid particle stays
//! within δ = 1 % of ρ0 throughout a run.
//!
//! Setup: the two channel benchmarks as run for C10 (Newtonian Poiseuille, thesis set-up) and C11
//! (second-order channel, 150 × 17), and the default die-swell scene as run for C22a (100 × 13,
//! De = 0.272, to steady swell); `summary.json`'s `max_density_deviation` is the largest
//! |ρ − ρ0|/ρ0 over fluid particles and all steps.
//!
//! Parameters: δ = 0.01, multiplier 4 on c² (c = 8.94e-3 m/s, 113 m/s and 149 m/s).
//!
//! Acceptance: classified, not tuned: reproduced when max |ρ − ρ0|/ρ0 ≤ δ = 0.01 over all three
//! runs (the rule's design target), not reproduced otherwise; every run must end normally. In
//! periodic channels no pressure gradient drives the flow, so the variation is expected far below
//! δ; the die (inflow, exit, free surface) is the demanding case.

use crate::common::scene_run;
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let pois = scene_run("poiseuille-quintic", "poiseuille-newtonian", &[]);
    let chan = crate::fig4_5_second_order_channel::coarse_run();
    let die = scene_run("die-swell-default", "die-swell", &["output.vtk=false"]);
    let runs = [
        ("Poiseuille", &pois),
        ("second-order channel", &chan),
        ("default die", &die),
    ];
    let worst = runs
        .iter()
        .map(|(_, r)| r.summary.max_density_deviation)
        .fold(0.0, f64::max);
    let mut m = Measurement::classify_at_most(worst, 0.01);
    for (name, r) in runs {
        let s = &r.summary;
        m.detail(format!(
            "{name}: c = {:.3e} m/s, max |ρ − ρ0|/ρ0 = {:.2e}, status {}",
            s.sound_speed, s.max_density_deviation, s.status
        ));
        m.require(
            s.status == "ok" && s.steps > 0,
            format!("the {name} run ended normally"),
        );
    }
    m
}
