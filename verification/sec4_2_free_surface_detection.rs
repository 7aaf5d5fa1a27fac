//! # C9 — free-surface detection by number density
//!
//! Source: thesis §4.2 (a particle is on the free surface when `n_i < 0.8 n_ref`, with the kernel
//! sum `n_i = Σ_j W_ij`); physics.md §5.3.
//!
//! Goal: on a flat free surface the criterion flags the top row and none of the rows below it.
//! Also measured (a finding, not a thesis claim): how deep the flags reach on the thesis's
//! anisotropic die array, where the surface-normal spacing is dy = h/4 rather than h/1.6.
//!
//! Setup: a slab periodic in x (so the rows are uniform and no lateral edge exists), top surface
//! at y = 0, bottom surface far below; number density from `operators::number_density` (self term
//! included), detection from `free_surface::detect` with `n_ref = max_i n_i`, quintic kernel.
//!
//! Parameters: square lattice (dx = 1, 24 columns, 24 rows) and the die array (1e-3 × 4e-4 m,
//! 24 columns, 40 rows); h = 1.6·max(dx, dy); threshold 0.8.
//!
//! Acceptance: on the square lattice (h = 1.6 dx, the set-up of the claim) every top-row
//! particle flagged and none of the next three rows (exact, a yes/no property). Metric: the
//! square lattice's top-row `n/n_ref`, which must lie below the threshold 0.8 (physics.md: 0.675;
//! the next rows 0.917, 0.992, 1.000). On the die array the top row must be flagged and the
//! flagged band must be two rows deep, no more (measured: the second row's n/n_ref is below 0.8
//! there, the third's above; an exact yes/no property of the lattice).

use crate::common::{Array, DIE, SQUARE};
use crate::harness::Measurement;
use nalgebra::Vector2;
use swellsph::free_surface::{detect, DEFAULT_THRESHOLD};
use swellsph::kernel::QuinticSpline;
use swellsph::lattice::{rectangular, ParticleBlock};
use swellsph::neighbours::Domain;
use swellsph::operators::number_density;
use swellsph::register::Status;

/// Returns (n/n_ref per row from the top, flagged per row from the top), rows 0..5.
fn rows(a: &Array, columns: i64, depth: i64) -> (Vec<f64>, Vec<bool>, Vec<bool>) {
    let h = a.h(1.6);
    let x = rectangular(
        0..=columns - 1,
        -(depth - 1)..=0,
        a.dx,
        a.dy,
        Vector2::zeros(),
    );
    let domain = Domain::periodic_x(-0.5 * a.dx, columns as f64 * a.dx);
    let block = ParticleBlock::new(QuinticSpline, h, domain, x, a.dx * a.dy, 1000.0).expect("slab");
    let mut n = vec![0.0; block.x.len()];
    number_density(&block.ctx(), &mut n);
    let mut surface = vec![false; n.len()];
    let info = detect(&n, &vec![true; n.len()], DEFAULT_THRESHOLD, &mut surface);
    let row_of = |k: usize| (-(block.x[k].y / a.dy).round()) as usize;
    let mut ratio = vec![0.0; 5];
    let mut all = vec![true; 5];
    let mut any = vec![false; 5];
    for k in 0..n.len() {
        let r = row_of(k);
        if r < 5 {
            ratio[r] = n[k] / info.n_ref;
            all[r] &= surface[k];
            any[r] |= surface[k];
        }
    }
    (ratio, all, any)
}

pub fn check() -> Measurement {
    let mut m = Measurement::at_most(0.0, DEFAULT_THRESHOLD, Status::Reproduced);
    let mut worst: f64 = 0.0;
    for (a, depth) in [(SQUARE, 24), (DIE, 40)] {
        let (ratio, all, any) = rows(&a, 24, depth);
        m.detail(format!(
            "{:<28} n/n_ref by row from the top: {}",
            a.name,
            ratio
                .iter()
                .map(|r| format!("{r:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        m.require(all[0], format!("{}: whole top row flagged", a.name));
        if a.name == SQUARE.name {
            m.require(
                !any[1] && !any[2] && !any[3],
                format!("{}: rows 1–3 below not flagged", a.name),
            );
            worst = worst.max(ratio[0]);
        } else {
            let band = any.iter().take_while(|&&f| f).count();
            m.require(
                band == 2 && !any[2],
                format!("{}: the flagged band is {band} row(s) deep (2)", a.name),
            );
        }
    }
    m.value = worst;
    m
}
