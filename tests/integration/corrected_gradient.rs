//! The corrected velocity gradient (`operators::corrected_gradient_at`) that sets the ISPH
//! free-surface pressure with the full-stress viscous term: exact for a linear field on a
//! jittered block up to its edges, where the plain difference form (3.16) loses about half the
//! derivative normal to the edge (the half-plane integral of `x_n ∂_n W` is 1/2), corners included.

use nalgebra::{Matrix2, Vector2};
use swellsph::kernel::QuinticSpline;
use swellsph::lattice::{jitter, rectangular, ParticleBlock};
use swellsph::neighbours::Domain;
use swellsph::operators::{corrected_gradient_at, gradient_at};

#[test]
fn the_corrected_gradient_is_exact_for_a_linear_field_up_to_a_free_edge() {
    let dx = 1e-3;
    let mut x = rectangular(0..=29, 0..=19, dx, dx, Vector2::new(0.5 * dx, 0.5 * dx));
    jitter(&mut x, dx, dx, 0.1, 11);
    let b = ParticleBlock::new(QuinticSpline, 1.6e-3, Domain::open(), x, dx * dx, 1000.0).unwrap();
    let ctx = b.ctx();
    let g = Matrix2::new(3.0, -1.0, 2.0, 0.5);
    let v = b.sample(|x| g * x + Vector2::new(0.2, -0.1));
    let (mut worst, mut top, mut checked) = (0.0f64, Vec::new(), 0);
    for i in 0..b.x.len() {
        let l = corrected_gradient_at(&ctx, i, &v);
        let e = (l - g).abs().max() / g.abs().max();
        worst = worst.max(e);
        checked += 1;
        if b.x[i].y > 19.0 * dx && (5.0 * dx..25.0 * dx).contains(&b.x[i].x) {
            top.push(gradient_at(&ctx, i, &v)[(1, 1)] / g[(1, 1)]);
        }
    }
    assert_eq!(checked, 600);
    // Exact up to round-off (sums of ~30 terms of size |g| x / h): measured 9.5e-15.
    assert!(worst <= 1e-10, "corrected gradient off by {worst:e} of |G|");
    // The plain form on the top row: ∂v_y/∂y about half (measured 0.45–0.57 on the jittered row).
    assert!(!top.is_empty());
    for r in &top {
        assert!(
            (0.35..0.7).contains(r),
            "plain ∂v_y/∂y / G_yy = {r} on the top row"
        );
    }
}
