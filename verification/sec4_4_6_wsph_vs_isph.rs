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
//! |S_ISPH/S_WSPH − 1| ≤ 0.01 (the acceptance bound of 1 %; the thesis's own gap is 0.5 %, and the
//! run-to-run noise of a steady mean swell is measured by C27). Metric: that relative difference;
//! when the ISPH run does not reach steady swell (not reproduced whatever the metric), the
//! difference of the mean swell it measured over its last 5 ms before it stopped (from its
//! `history.csv`), or 1 when it measured none. The check fails outright if the WSPH run
//! (C22a's) is not steady. In the default suite: the WSPH run is C22a's, the ISPH run stops
//! at about 25 ms.

use crate::common::{last_window_swell, ppe_line, scene_run};
use crate::harness::Measurement;
use swellsph::register::Status;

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
    let s_w = mean(&wsph.summary);
    let isph_steady = steady(&isph.summary);
    // A run that broke has no steady swell: compare what it measured before, the mean swell over
    // its last steady window (a run that never measured one gives 1).
    let s_i = if isph_steady {
        mean(&isph.summary)
    } else {
        last_window_swell(&isph.dir, 0.005)
    };
    let metric = if s_i.is_finite() {
        (s_i / s_w - 1.0).abs()
    } else {
        1.0
    };
    let mut m = Measurement::classify_at_most(metric, 0.01);
    if !isph_steady {
        m.status = Status::NotReproduced;
        m.detail(format!(
            "the ISPH run is not steady: its mean swell over the 5 ms before it stopped is {s_i:.4} (the metric compares that)"
        ));
    }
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
