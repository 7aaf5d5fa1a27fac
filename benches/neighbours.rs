//! Neighbour search cost per particle at 1e3, 1e4 and 1e5 particles (claim C7's O(N) scaling).
//!
//! `cargo bench --bench neighbours`. Particles on a jittered lattice of spacing dx with the
//! quintic support 3 · 1.6 dx (≈ 86 neighbours, as in the thesis set-ups); the counter reports
//! particles per second, so a flat ns/particle means O(N).

use divan::counter::ItemsCount;
use divan::Bencher;
use nalgebra::Vector2;
use swellsph::lattice::jitter;
use swellsph::neighbours::{CellList, Domain, NeighbourList};

fn main() {
    divan::main();
}

fn cloud(n: usize) -> Vec<Vector2<f64>> {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut x: Vec<_> = (0..n)
        .map(|k| Vector2::new((k % side) as f64, (k / side) as f64))
        .collect();
    jitter(&mut x, 1.0, 1.0, 0.1, 12345);
    x
}

#[divan::bench(args = [1_000, 10_000, 100_000])]
fn build_and_query(bencher: Bencher, n: usize) {
    let x = cloud(n);
    let radius = 3.0 * 1.6;
    let mut cells = CellList::new();
    let mut nl = NeighbourList::new();
    bencher
        .counter(ItemsCount::new(n))
        .bench_local(|| cells.search(&x, radius, &Domain::open(), &mut nl).unwrap());
}
