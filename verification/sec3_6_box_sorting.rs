//! # C7 — box-sorting neighbour search
//!
//! Source: thesis §3.6 (neighbour search by box sorting: boxes of the kernel's support size, each
//! particle scanning its own and the adjacent boxes); physics.md §1.3.
//!
//! Goal: the cell list finds exactly the pairs `|x_ij| < κh` of the O(N²) all-pairs search, in
//! open and x-periodic domains, including particles lying exactly on cell faces and at exactly the
//! search radius; and it returns the same lists whatever the thread count.
//!
//! Setup: property tests (proptest, fixed seed; failures kept in `proptest-regressions/`) over
//! three kinds of cloud: (i) uniform random points; (ii) points on a half-radius grid, so that
//! many sit on cell faces and many pairs are exactly one radius apart; (iii) an x-periodic strip,
//! with points up to 20 % of a period outside the periodic interval (as just before re-wrapping).
//! Lists are compared after sorting each by `j`. Determinism: 5000 random points searched in a
//! 1-thread and a 2-thread pool.
//!
//! Parameters: 0–250 points per case, 600 cases; radius 0.3–1.5 (clouds i, iii) or 1 (ii);
//! periodic length 2–8 radii.
//!
//! Acceptance: exact equality — the metric is the number of cases whose lists differ, which must
//! be 0. Both searches decide with the same `Domain::x_ij` and the same strict `r² < R²`, so no
//! tolerance is needed or allowed. Scaling is O(N) by construction and is measured by the
//! `neighbours` bench, not here.

use crate::harness::Measurement;
use nalgebra::Vector2;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngAlgorithm, TestRng, TestRunner};
use std::cell::Cell;
use swellsph::lattice::SplitMix64;
use swellsph::neighbours::{all_pairs, CellList, Domain, NeighbourList};
use swellsph::register::Status;

const SEED: [u8; 32] = *b"swellsph-C7-box-sorting-search-1";

fn cloud(
    kind: u8,
    pts: &[(f64, f64)],
    radius: f64,
    period: f64,
) -> (Vec<Vector2<f64>>, Domain, f64) {
    match kind {
        0 => (
            pts.iter()
                .map(|&(a, b)| Vector2::new(6.0 * a, 4.0 * b))
                .collect(),
            Domain::open(),
            radius,
        ),
        1 => (
            pts.iter()
                .map(|&(a, b)| Vector2::new((a * 12.0).floor() * 0.5, (b * 8.0).floor() * 0.5))
                .collect(),
            Domain::open(),
            1.0,
        ),
        _ => {
            let length = period * radius;
            let x_min = -1.3;
            (
                pts.iter()
                    .map(|&(a, b)| Vector2::new(x_min + (1.4 * a - 0.2) * length, 3.0 * b))
                    .collect(),
                Domain::periodic_x(x_min, length),
                radius,
            )
        }
    }
}

fn search(x: &[Vector2<f64>], radius: f64, domain: &Domain) -> NeighbourList {
    let mut nl = NeighbourList::new();
    CellList::new()
        .search(x, radius, domain, &mut nl)
        .expect("valid cloud");
    nl
}

pub fn check() -> Measurement {
    let mut m = Measurement::at_most(0.0, 0.0, Status::Reproduced);
    let config = Config {
        cases: 600,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        source_file: Some(file!()),
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &SEED));
    let mismatches = Cell::new(0usize);
    let pairs = Cell::new(0usize);
    let strategy = (
        0u8..3,
        prop::collection::vec((0.0..1.0f64, 0.0..1.0f64), 0..250),
        0.3..1.5f64,
        2.0..8.0f64,
    );
    let result = runner.run(&strategy, |(kind, pts, radius, period)| {
        let (x, domain, radius) = cloud(kind, &pts, radius, period);
        let fast = search(&x, radius, &domain).sorted();
        let slow = all_pairs(&x, radius, &domain);
        pairs.set(pairs.get() + slow.pair_count());
        if fast != slow {
            mismatches.set(mismatches.get() + 1);
        }
        prop_assert_eq!(fast, slow, "cloud kind {}", kind);
        Ok(())
    });
    m.value = mismatches.get() as f64;
    m.require(
        result.is_ok(),
        format!(
            "cell list = all pairs: {:?}",
            result.err().map(|e| e.to_string())
        ),
    );
    m.detail(format!(
        "pairs compared over the last run of cases: {}",
        pairs.get()
    ));

    // Thread-count independence.
    // A fixed pseudo-random stream: the same 5000 points on every run.
    let mut rng = SplitMix64::new(0x5eed);
    let x: Vec<Vector2<f64>> = (0..5000)
        .map(|_| Vector2::new(50.0 * rng.next_f64(), 20.0 * rng.next_f64()))
        .collect();
    let domain = Domain::periodic_x(0.0, 50.0);
    let with = |t: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .expect("thread pool")
            .install(|| search(&x, 1.2, &domain))
    };
    let (one, two) = (with(1), with(2));
    m.require(
        one == two,
        format!(
            "1 and 2 threads give identical lists ({} pairs)",
            one.pair_count()
        ),
    );
    m
}
