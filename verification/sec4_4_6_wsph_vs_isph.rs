//! # C22 — WSPH and ISPH mean swell agree (thesis: 1.362 vs 1.355 at De = 0.272)
//!
//! Source: thesis §4.4.6, figs. 4-16 and 4-17 (the default die at v = 6.8 m/s, Ψ1 = −4e-3,
//! Ψ2 = 0.1Ψ1, form Ab, solved once with WSPH and once with ISPH; mean swell 1.362 and 1.355,
//! 0.5 % apart); physics.md §5.2.
//!
//! Goal: run the default die-swell scene with both solvers to steady swell and compare their
//! mean swell ratios (the mean of the ratios at x = 0.21, 0.23 and 0.25 m).
//!
//! Setup: WSPH: the built-in `die-swell` scene as shipped (the run of C22a, shared in one
//! process). ISPH: the same scene with `solver.kind = "isph"` (projection, BiCGSTAB, dt =
//! 0.175 h/v or the viscous bound), nothing else changed.
//!
//! Parameters: as C22a (100 × 13, quintic, h = 1.6 dx, controller to 6.8 m/s at x = 0.185 m).
//!
//! Acceptance: classified: reproduced when both runs reach steady swell and
//! |S_ISPH/S_WSPH − 1| ≤ 0.01 (the acceptance bound of 1 %; the thesis's own gap is 0.5 %, and the measured
//! run-to-run noise of a steady mean swell is 0.0055, 0.5 %). Metric: that relative difference,
//! or 1 when the ISPH run does not reach steady swell (no ISPH swell to compare). The check
//! fails outright if the WSPH run (C22a's) is not steady.
//! Slow (two die runs, ~5 min of 2 cores for WSPH): `cargo test --release --test verification
//! -- --ignored C22`.

use crate::common::{ppe_line, scene_run};
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let wsph = scene_run("die-swell-default", "die-swell", &["output.vtk=false"]);
    let isph = scene_run(
        "die-swell-isph",
        "die-swell",
        &["output.vtk=false", "solver.kind=\"isph\""],
    );
    let steady =
        |s: &swellsph::run::Summary| s.status == "ok" && s.die.as_ref().is_some_and(|d| d.steady);
    let mean = |s: &swellsph::run::Summary| s.swell_ratio.as_ref().map_or(f64::NAN, |w| w.mean);
    let (s_w, s_i) = (mean(&wsph.summary), mean(&isph.summary));
    let metric = if steady(&isph.summary) {
        (s_i / s_w - 1.0).abs()
    } else {
        1.0
    };
    let mut m = Measurement::classify_at_most(metric, 0.01);
    m.require(
        steady(&wsph.summary),
        format!(
            "the WSPH run reached steady swell (status {})",
            wsph.summary.status
        ),
    );
    m.detail(format!(
        "WSPH: mean swell {s_w:.4} (thesis 1.362), {:.0} s",
        wsph.summary.wall_seconds
    ));
    let i = &isph.summary;
    m.detail(format!(
        "ISPH: status {}, {} steps to t = {:.4e} s, mean swell {s_i:.4} (thesis 1.355), {:.0} s{}",
        i.status,
        i.steps,
        i.t_end,
        i.wall_seconds,
        i.message
            .as_deref()
            .map_or(String::new(), |e| format!(": {e}"))
    ));
    if let Some(ppe) = &i.ppe {
        m.detail(ppe_line(ppe));
    }
    m
}
