//! # C23i — the projection keeps ISPH as incompressible as WSPH's 1 % design target
//!
//! Source: thesis §3.5 (ISPH: "the density is kept constant", the projection of Cummins &
//! Rudman 1999 enforces ∇·v = 0); physics.md §5.2 (report max |∇·v|Δt and the
//! number-density drift, state the bound).
//!
//! Goal: measure what the projection leaves behind in three ISPH runs of increasing difficulty
//! and hold it to a stated bound.
//!
//! Setup: the Newtonian Poiseuille run of C10i, the second-order channel of C11i (150 × 17) and
//! the Newtonian die (`die-swell` with `solver.kind = "isph"`, `fluid.psi1 = 0`, run to steady
//! swell). Two numbers per run, from `summary.json`'s `ppe`: `max_number_density_drift`, the
//! largest |n_i/n_0 − 1| over fluid particles whose support is full (no free-surface
//! neighbour), after each step, over all steps (n_0: the largest fluid n after the first
//! step); and `max_divergence_dt`, the largest |∇·v^{n+1}|Δt over fluid off the surface after
//! each projection (the relative volume change the projection leaves in one step).
//!
//! Parameters: BiCGSTAB, relative tolerance 1e-8, volume floor 1e-10 (`solver.ppe`); dt =
//! 0.175 h/v or the viscous bound.
//!
//! Acceptance: the bound is WSPH's: the sound-speed rule (3.38) is designed for a density
//! variation δ = 1 % (C23), and an incompressible solver that drifts further than a weakly
//! compressible one buys nothing. Metric: the largest number-density drift of the three runs
//! over δ = 0.01; reproduced when ≤ 1, classified. The per-step divergence is reported beside
//! it: the approximate projection (the Laplacian (3.37) is not the divergence of the gradient
//! (3.16) it corrects with) leaves a divergence the solver tolerance cannot remove, and its
//! sum over steps is what the drift measures. In the default suite: the two channel runs are
//! C10i's and C11i's; the die is the one run of its own.

use crate::common::{ppe_line, scene_run};
use crate::harness::Measurement;

/// δ of the sound-speed rule (3.38), WSPH's design density variation.
const DELTA: f64 = 0.01;

pub fn check() -> Measurement {
    let runs = [
        (
            "Poiseuille (C10i)",
            crate::eq4_3_transient_poiseuille::isph_run(),
        ),
        (
            "second-order channel 150 × 17 (C11i)",
            crate::fig4_5_second_order_channel::isph_run(),
        ),
        (
            "Newtonian die 100 × 13",
            scene_run(
                "die-swell-isph-newtonian",
                "die-swell",
                &["output.vtk=false", "solver.kind=\"isph\"", "fluid.psi1=0"],
            ),
        ),
    ];
    let mut drift: f64 = 0.0;
    let mut lines = vec![];
    let mut complete = true;
    for (name, run) in &runs {
        let s = &run.summary;
        complete &= s.status == "ok";
        match &s.ppe {
            Some(ppe) => {
                drift = drift.max(ppe.max_number_density_drift);
                lines.push(format!("{name}: status {}, {}", s.status, ppe_line(ppe)));
            }
            None => {
                complete = false;
                lines.push(format!("{name}: no PPE summary (not an ISPH run?)"));
            }
        }
    }
    let mut m = Measurement::classify_at_most(drift / DELTA, 1.0);
    m.require(complete, "all three ISPH runs completed");
    for l in lines {
        m.detail(l);
    }
    m
}
