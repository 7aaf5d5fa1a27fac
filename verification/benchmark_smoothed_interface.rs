//! # C29 — the smoothed interface measures a jet's thickness to 0.2 % of H
//!
//! Source: the benchmark die's surface measure (`observe::interface_extent`, README "The
//! benchmark die"): the thickness of the extrudate at a station is the distance between the
//! crossings of the 1/2 level of the fluid's colour function `c(x) = Σ_j V_j W(x − x_j)` across it,
//! a measure that does not jump with the particle columns as the outermost particles do. On a plane
//! surface of a lattice the two half-lattices are mirror images across the surface, so `c = 1/2`
//! there up to the kernel's summation error.
//!
//! Goal: the measure's error on a straight jet of known thickness.
//!
//! Setup: a straight lattice jet of ny rows at spacing dx = H/ny (H = 0.01 m), 61 columns, volumes
//! dx², measured across the line x = 0.3 dx (between two columns); h = 1.6 dx; quintic
//! (the scenes' kernel), cubic and Wendland C2; ny = 10, 20, 40.
//!
//! Parameters: thickness error |(y_top − y_bottom) − H| / H, and each crossing's distance from the
//! lattice's surface (y = 0 and y = H) over H.
//!
//! Acceptance: metric the quintic kernel's thickness error at ny = 20 ≤ 2e-3 (0.2 % of H: a tenth of
//! the finest ladder level's spacing H/40 would be 2.5e-3 H, so the measure adds nothing a ladder
//! could see); every kernel and ny (and each crossing) within the same bound; a line with no fluid
//! and a line through walls only measure nothing. Default suite (milliseconds).
//! `cargo test --release --test verification -- C29`.

use crate::harness::Measurement;
use nalgebra::Vector2;
use swellsph::kernel::{CubicSpline, Kernel, QuinticSpline, WendlandC2};
use swellsph::observe::interface_extent;
use swellsph::particles::Kind;
use swellsph::register::Status;

const H: f64 = 0.01;
const BOUND: f64 = 2e-3;

/// A straight jet of `ny` rows, y ∈ (0, H), 61 columns from x = −30 dx to 30 dx.
fn lattice_jet(ny: usize) -> (Vec<Vector2<f64>>, Vec<f64>, f64) {
    let dx = H / ny as f64;
    let x: Vec<_> = (0..ny)
        .flat_map(|k| (-30..=30).map(move |a| Vector2::new(a as f64 * dx, (k as f64 + 0.5) * dx)))
        .collect();
    let n = x.len();
    (x, vec![dx * dx; n], dx)
}

/// (thickness error, largest crossing error) over H; NaN when nothing is measured.
fn errors<K: Kernel>(kernel: K, ny: usize) -> (f64, f64) {
    let (x, volume, dx) = lattice_jet(ny);
    let kind = vec![Kind::Fluid; x.len()];
    match interface_extent(kernel, 1.6 * dx, &x, &volume, &kind, 0.3 * dx) {
        Some((lo, hi)) => (
            ((hi - lo) - H).abs() / H,
            (lo.abs().max((hi - H).abs())) / H,
        ),
        None => (f64::NAN, f64::NAN),
    }
}

pub fn check() -> Measurement {
    let mut all = Vec::new();
    for ny in [10, 20, 40] {
        all.push((QuinticSpline::NAME, ny, errors(QuinticSpline, ny)));
        all.push((CubicSpline::NAME, ny, errors(CubicSpline, ny)));
        all.push((WendlandC2::NAME, ny, errors(WendlandC2, ny)));
    }
    let quintic_20 = all
        .iter()
        .find(|(k, ny, _)| *k == QuinticSpline::NAME && *ny == 20)
        .map_or(f64::NAN, |(_, _, e)| e.0);
    let mut m = Measurement::at_most(quintic_20, BOUND, Status::Reproduced);
    for (kernel, ny, (thickness, crossing)) in &all {
        m.require(
            *thickness <= BOUND && *crossing <= BOUND,
            format!("{kernel}, ny = {ny}: thickness error {thickness:.2e} H, crossings within {crossing:.2e} H"),
        );
    }
    // Vacuous cases: a line beyond the jet's end, and a jet of wall particles.
    let (x, volume, dx) = lattice_jet(20);
    let far = interface_extent(
        QuinticSpline,
        1.6 * dx,
        &x,
        &volume,
        &vec![Kind::Fluid; x.len()],
        1.0,
    );
    let walls = interface_extent(
        QuinticSpline,
        1.6 * dx,
        &x,
        &volume,
        &vec![Kind::Wall; x.len()],
        0.0,
    );
    m.require(
        far.is_none() && walls.is_none(),
        "no fluid across the line: nothing measured",
    );
    m
}
