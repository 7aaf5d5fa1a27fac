//! Whole-field operators against their per-particle definitions, serial against parallel.
//!
//! The whole-field versions are the fast path used by solvers; `*_at` evaluated one particle at a
//! time in a plain loop is the obviously correct reference. Results must be bit-identical, with 1
//! and with 2 threads, on a jittered, x-periodic cloud (so periodic displacements are exercised).

use nalgebra::{Matrix2, Vector2};
use swellsph::kernel::QuinticSpline;
use swellsph::lattice::{jitter, rectangular, ParticleBlock};
use swellsph::neighbours::Domain;
use swellsph::operators::*;

fn block() -> ParticleBlock<QuinticSpline> {
    let (dx, dy) = (1e-3, 4e-4);
    let mut x = rectangular(0..=59, 0..=24, dx, dy, Vector2::new(0.5 * dx, 0.5 * dy));
    jitter(&mut x, dx, dy, 0.1, 7);
    let domain = Domain::periodic_x(0.0, 0.06);
    for p in &mut x {
        domain.wrap(p);
    }
    let mut b = ParticleBlock::new(QuinticSpline, 1.6e-3, domain, x, dx * dy, 1000.0).unwrap();
    // Non-uniform density, so the ρ factors of the product rule matter.
    for (k, r) in b.rho.iter_mut().enumerate() {
        *r = 1000.0 + (k % 7) as f64;
    }
    b
}

fn with_threads<T: Send>(t: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(t)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn whole_field_equals_per_particle_for_any_thread_count() {
    let b = block();
    let ctx = b.ctx();
    let n = b.x.len();
    let s = b.sample(|x| (40.0 * x.x).sin() + x.y * x.y * 1e3);
    let v = b.sample(|x| Vector2::new(x.y * 10.0, (30.0 * x.x).cos()));
    let t = b.sample(|x| Matrix2::new(x.x, x.y, x.y, -x.x) * 1e3);

    let reference = (
        (0..n).map(|i| gradient_at(&ctx, i, &s)).collect::<Vec<_>>(),
        (0..n).map(|i| gradient_at(&ctx, i, &v)).collect::<Vec<_>>(),
        (0..n)
            .map(|i| div_over_rho_at(&ctx, i, &t))
            .collect::<Vec<_>>(),
        (0..n)
            .map(|i| laplacian_at(&ctx, i, &v))
            .collect::<Vec<_>>(),
        (0..n)
            .map(|i| second_derivative_at(&ctx, i, &s))
            .collect::<Vec<_>>(),
        (0..n)
            .map(|i| number_density_at(&ctx, i))
            .collect::<Vec<_>>(),
    );
    for threads in [1, 2] {
        let got = with_threads(threads, || {
            let mut gs = vec![Vector2::zeros(); n];
            let mut gv = vec![Matrix2::zeros(); n];
            let mut dt = vec![Vector2::zeros(); n];
            let mut lv = vec![Vector2::zeros(); n];
            let mut hs = vec![Matrix2::zeros(); n];
            let mut nd = vec![0.0; n];
            gradient(&ctx, &s, &mut gs);
            gradient(&ctx, &v, &mut gv);
            div_over_rho(&ctx, &t, &mut dt);
            laplacian(&ctx, &v, &mut lv);
            second_derivative(&ctx, &s, &mut hs);
            number_density(&ctx, &mut nd);
            (gs, gv, dt, lv, hs, nd)
        });
        assert_eq!(
            got, reference,
            "whole-field operators differ with {threads} thread(s)"
        );
    }
}

#[test]
fn product_rule_divergence_is_pairwise_antisymmetric() {
    // Σ_i m_i (1/ρ_i)(∇·T)_i = Σ_i Σ_j m_i m_j (T_i/ρ_i² + T_j/ρ_j²) ∇_i W_ij = 0: momentum is
    // conserved exactly by the stress term. Holds to rounding for any field and any cloud.
    let b = block();
    let ctx = b.ctx();
    let t = b.sample(|x| Matrix2::new((50.0 * x.x).sin(), x.y, x.x, (20.0 * x.y).cos()) * 1e4);
    let mut d = vec![Vector2::zeros(); b.x.len()];
    div_over_rho(&ctx, &t, &mut d);
    let total: Vector2<f64> = d.iter().zip(&b.mass).map(|(d, m)| d * *m).sum();
    let scale: f64 = d.iter().zip(&b.mass).map(|(d, m)| d.norm() * m).sum();
    assert!(
        total.norm() <= 1e-12 * scale,
        "net force {total:?} vs scale {scale}"
    );
}

#[test]
fn fused_momentum_sums_equal_the_separate_operators_to_the_bit() {
    // momentum_sums_at is the solver's fast path for the momentum equation (Case 3); the four
    // operators it fuses are its reference. Every combination it serves: with and without an
    // elastic stress, product-form and difference-form pressure gradient.
    let b = block();
    let ctx = b.ctx();
    let n = b.x.len();
    let p = b.sample(|x| 1e5 + (40.0 * x.x).sin() * 1e3 + x.y * 1e4);
    let v = b.sample(|x| Vector2::new(x.y * 10.0, (30.0 * x.x).cos()));
    let t = b.sample(|x| Matrix2::new(x.x, x.y, x.y, -x.x) * 1e3);
    let bits = |v: Vector2<f64>| [v.x.to_bits(), v.y.to_bits()];
    let moving = |j: usize| !j.is_multiple_of(4);
    for symmetric in [true, false] {
        for stress in [Some(t.as_slice()), None] {
            for i in 0..n {
                let sums = momentum_sums_at(&ctx, i, stress, &p, symmetric, &v, stress, moving);
                let (div, grad, lap) = (sums.div, sums.grad, sums.lap);
                // The full-stress term's sum (here of the stress field itself, as a stand-in
                // for μLᵀ/ρ²) over the "moving" neighbours.
                let div_lt_ref = stress.map_or(Vector2::zeros(), |t| {
                    transpose_divergence_at(&ctx, i, t, moving)
                });
                assert_eq!(bits(sums.div_lt), bits(div_lt_ref), "∇·(μLᵀ)/ρ at {i}");
                if stress.is_some() {
                    assert!(
                        sums.div_lt != Vector2::zeros(),
                        "a vacuous fourth sum at {i}"
                    );
                }
                let div_ref = stress.map_or(Vector2::zeros(), |t| div_over_rho_at(&ctx, i, t));
                let grad_ref = if symmetric {
                    grad_over_rho_symmetric_at(&ctx, i, &p)
                } else {
                    gradient_at(&ctx, i, &p)
                };
                let lap_ref = laplacian_at(&ctx, i, &v);
                assert_eq!(bits(div), bits(div_ref), "∇·ε/ρ at {i}");
                assert_eq!(
                    bits(grad),
                    bits(grad_ref),
                    "∇p at {i} (symmetric {symmetric})"
                );
                assert_eq!(bits(lap), bits(lap_ref), "∇²v at {i}");
            }
        }
    }
}

#[test]
fn kernel_terms_from_the_pair_table_give_the_same_bits_as_evaluated_ones() {
    // The solver's contexts read F_ij and W_ij from a PairTable computed once per search; the
    // reference evaluates them in each operator. Every operator that reads them, on the
    // jittered periodic cloud, with the table computed on 1 and on 2 threads.
    let b = block();
    let reference = b.ctx();
    let n = b.x.len();
    let s = b.sample(|x| (40.0 * x.x).sin() + x.y * x.y * 1e3);
    let v = b.sample(|x| Vector2::new(x.y * 10.0, (30.0 * x.x).cos()));
    let t = b.sample(|x| Matrix2::new(x.x, x.y, x.y, -x.x) * 1e3);
    let keep = |j: usize| !j.is_multiple_of(3);
    #[allow(clippy::type_complexity)]
    let evaluate = |ctx: &SphContext<QuinticSpline>| -> Vec<Vec<u64>> {
        let v2 = |v: Vector2<f64>| [v.x.to_bits(), v.y.to_bits()];
        let m2 = |m: Matrix2<f64>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        (0..n)
            .map(|i| {
                let mut row = vec![];
                row.extend(v2(gradient_at(ctx, i, &s)));
                row.extend(m2(gradient_at(ctx, i, &v)));
                row.push(divergence_over_at(ctx, i, keep, &v).to_bits());
                row.extend(v2(div_over_rho_at(ctx, i, &t)));
                row.extend(v2(laplacian_at(ctx, i, &v)));
                row.extend(v2(grad_over_rho_symmetric_at(ctx, i, &s)));
                row.extend(v2(mirror_pressure_gradient_at(ctx, i, &s)));
                row.push(number_density_at(ctx, i).to_bits());
                row.push(shepard_at(ctx, i, keep, &s).unwrap_or(f64::NAN).to_bits());
                for symmetric in [true, false] {
                    let m = momentum_sums_at(ctx, i, Some(&t), &s, symmetric, &v, Some(&t), keep);
                    row.extend(
                        v2(m.div)
                            .into_iter()
                            .chain(v2(m.grad))
                            .chain(v2(m.lap))
                            .chain(v2(m.div_lt)),
                    );
                }
                row
            })
            .collect()
    };
    let expected = evaluate(&reference);
    for threads in [1, 2] {
        let mut table = PairTable::new();
        with_threads(threads, || {
            table.compute(QuinticSpline, b.h, &b.domain, &b.x, &b.neighbours)
        });
        let mut cached = b.ctx();
        cached.pairs = Some(&table);
        assert!(
            evaluate(&cached) == expected,
            "cached kernel terms differ ({threads} thread(s))"
        );
        // And with the per-particle factors V_j, 1/ρ_j², p_j/ρ_j² read from ParticleTerms (as
        // the solver's momentum and continuity passes do), computed from the same `s` the
        // pressure sums are given.
        let mut terms = ParticleTerms::new();
        terms.compute(&b.mass, &b.rho, &s);
        assert!(
            evaluate(&cached.with_terms(&terms)) == expected,
            "per-particle factors change a result ({threads} thread(s))"
        );
    }
}
