//! # C20c — the thesis's die at its own resolution, 200 × 25, is unstable within 20 steps
//!
//! Source: the default die's resolution (`scenes/die-swell.toml`, README: "at 200 × 25 the Ψ1
//! term is unstable within 20 steps"); thesis §4.4.6 ran this die at 200 × 25; physics.md §3.8
//! (the second-order fluid with Ψ1 < 0 is ill-posed for short waves, the critical |Ψ1| falls
//! with h², C20a).
//!
//! Goal: show why the default die runs at 100 × 13, half the thesis's resolution in each
//! direction: with the thesis's fluid at 200 × 25 the run breaks within 20 steps, and it is the
//! Ψ1 term that breaks it.
//!
//! Setup: the built-in `die-swell` scene at `resolution.nx = 200`, `resolution.ny = 25` for
//! 0.2 ms (156 steps of 1.28 µs), from rest; two controls over the same 0.2 ms: the same die
//! with a Newtonian fluid at 200 × 25, and the thesis's fluid at the default 100 × 13.
//!
//! Parameters: ρ = 1000 kg/m³, μ = 10 Pa s, Ψ1 = −4e-3 Pa s², Ψ2 = 0.1Ψ1 (form Ab), the scene's
//! WSPH defaults (quintic kernel, h = 1.6·max spacing, lagged DA/Dt, Case 3).
//!
//! Acceptance: the metric is the step at which the 200 × 25 run stops on the run guard (the
//! steps it ran, 156, when it does not stop); at most 20, the step count of the statement. Both
//! controls must run through the 0.2 ms (status ok): the resolution alone (Newtonian at 200 × 25)
//! and the fluid alone (100 × 13) do not break.

use crate::common::scene_run;
use crate::harness::Measurement;
use swellsph::register::Status;

const FINE: [&str; 4] = [
    "resolution.nx=200",
    "resolution.ny=25",
    "time.t_end=2e-4",
    "output.times=[]",
];

pub fn check() -> Measurement {
    let fine = scene_run("die-200x25-0.2ms", "die-swell", &FINE);
    let s = &fine.summary;
    let failed_at = s.failure.as_ref().map(|f| f.step);
    let mut m = Measurement::at_most(
        failed_at.unwrap_or(s.steps) as f64,
        20.0,
        Status::Reproduced,
    );
    m.detail(format!(
        "200 × 25, second-order fluid: status {} after {} steps{}",
        s.status,
        s.steps,
        s.message
            .as_ref()
            .map(|e| format!(" ({e})"))
            .unwrap_or_default()
    ));
    m.require(
        s.status == "unstable" && failed_at.is_some(),
        "the 200 × 25 run stops on the run guard",
    );
    let newtonian = scene_run(
        "die-200x25-0.2ms-newtonian",
        "die-swell",
        &[FINE.as_slice(), &["fluid.model=\"newtonian\""]].concat(),
    );
    let coarse = scene_run(
        "die-100x13-0.2ms",
        "die-swell",
        &["time.t_end=2e-4", "output.times=[]"],
    );
    for (what, run) in [
        ("control: Newtonian at 200 × 25", &newtonian),
        ("control: the thesis's fluid at 100 × 13", &coarse),
    ] {
        m.require(
            run.summary.status == "ok" && run.summary.t_end >= 2e-4 * (1.0 - 1e-9),
            format!(
                "{what} runs through 0.2 ms (status {}, {} steps)",
                run.summary.status, run.summary.steps
            ),
        );
    }
    m
}
