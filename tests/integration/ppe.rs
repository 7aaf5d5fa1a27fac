//! The pressure Poisson equation: assembly against the SPH Laplacian, and the three solvers
//! (BiCGSTAB, sparse LU, the dense reference) against each other.

use nalgebra::Vector2;
use swellsph::kernel::QuinticSpline;
use swellsph::lattice::{rectangular, ParticleBlock};
use swellsph::neighbours::Domain;
use swellsph::operators::laplacian_at;
use swellsph::particles::{Kind, Particles};
use swellsph::ppe::{
    assemble, wall_extent, Bicgstab, Csr, DenseLu, PpeInput, PpeSystem, PressureSolver, SolveError,
    SparseLu,
};

const RHO0: f64 = 1000.0;
const DT: f64 = 1e-4;

/// A 16 × 12 fluid lattice (dx = 1 mm, h = 1.6 dx) whose outermost ring is the free surface,
/// with `p` vanishing on that ring: `p = (x − x0)(x1 − x)(y − y0)(y1 − y) · 1e12` Pa.
fn block() -> (ParticleBlock<QuinticSpline>, Vec<Kind>, Vec<bool>, Vec<f64>) {
    let (nx, ny) = (16i64, 12i64);
    let origin = Vector2::new(0.5 * DX, 0.5 * DX);
    let x = rectangular(0..=nx - 1, 0..=ny - 1, DX, DX, origin);
    let b = ParticleBlock::new(QuinticSpline, 1.6 * DX, Domain::open(), x, DX * DX, RHO0).unwrap();
    let (x0, x1) = (0.5 * DX, (nx as f64 - 0.5) * DX);
    let (y0, y1) = (0.5 * DX, (ny as f64 - 0.5) * DX);
    let edge = |v: f64, a: f64, c: f64| (v - a).abs() < 1e-9 || (v - c).abs() < 1e-9;
    let surface: Vec<bool> =
        b.x.iter()
            .map(|p| edge(p.x, x0, x1) || edge(p.y, y0, y1))
            .collect();
    let p: Vec<f64> =
        b.x.iter()
            .map(|q| (q.x - x0) * (x1 - q.x) * (q.y - y0) * (y1 - q.y) * 1e12)
            .collect();
    let kind = vec![Kind::Fluid; b.x.len()];
    (b, kind, surface, p)
}

/// The PPE input with no predicted velocity at the walls (`v* = 0`: a zero normal gradient);
/// `zeros` holds one zero vector per particle.
fn input<'a>(
    kind: &'a [Kind],
    surface: &'a [bool],
    div: &'a [f64],
    zeros: &'a [Vector2<f64>],
) -> PpeInput<'a> {
    PpeInput {
        kind,
        surface,
        div,
        v_star: zeros,
        normal: zeros,
        dt: DT,
        rho0: RHO0,
        volume_tolerance: 0.0,
        surface_pressure: None,
        wall_flux_spacing: None,
    }
}

/// The block's PPE with the right-hand side of `block`'s pressure, after `edit` of the surface
/// flags.
fn block_system(edit: impl FnOnce(&mut Vec<bool>)) -> PpeSystem {
    let (b, kind, mut surface, p_exact) = block();
    edit(&mut surface);
    let ctx = b.ctx();
    let div: Vec<f64> = (0..b.x.len())
        .map(|i| DT * laplacian_at(&ctx, i, &p_exact) / RHO0)
        .collect();
    let mut sys = PpeSystem::default();
    let zeros = vec![Vector2::zeros(); kind.len()];
    assemble(&ctx, &input(&kind, &surface, &div, &zeros), &mut sys);
    sys
}

/// Spacing and smoothing length of the test channels \[m\].
const DX: f64 = 1e-3;
const H: f64 = 1.6 * DX;

fn channel_domain() -> Domain {
    Domain::periodic_x(0.0, 20.0 * DX)
}

/// A periodic channel, 20 × 10 fluid particles between 5 wall + dummy rows on each side, and its
/// neighbour lists.
fn channel() -> (Particles, swellsph::neighbours::NeighbourList) {
    let particles = Particles::channel(20, 10, DX, DX, 5, RHO0);
    let mut neighbours = swellsph::neighbours::NeighbourList::new();
    swellsph::neighbours::CellList::new()
        .search(&particles.x, 3.0 * H, &channel_domain(), &mut neighbours)
        .unwrap();
    (particles, neighbours)
}

/// The closed channel's PPE data for a fluid at rest under gravity `g`: no divergence, the
/// uniform predicted velocity `v* = −g Δt`, the boundary normals from the mirrors.
struct GravityChannel {
    particles: Particles,
    neighbours: swellsph::neighbours::NeighbourList,
    surface: Vec<bool>,
    div: Vec<f64>,
    v_star: Vec<Vector2<f64>>,
    normal: Vec<Vector2<f64>>,
}

impl GravityChannel {
    fn new(g: f64) -> Self {
        let (particles, neighbours) = channel();
        let n = particles.len();
        let normal = (0..n)
            .map(|i| match particles.kind[i] {
                Kind::Fluid => Vector2::zeros(),
                _ => (particles.mirror[i] - particles.x[i]).normalize(),
            })
            .collect();
        GravityChannel {
            particles,
            neighbours,
            surface: vec![false; n],
            div: vec![0.0; n],
            v_star: vec![Vector2::new(0.0, -g * DT); n],
            normal,
        }
    }

    /// Its PPE input, every fluid particle in a wall particle's support carrying the flux.
    fn input(&self) -> PpeInput<'_> {
        PpeInput {
            kind: &self.particles.kind,
            surface: &self.surface,
            div: &self.div,
            v_star: &self.v_star,
            normal: &self.normal,
            dt: DT,
            rho0: RHO0,
            volume_tolerance: 0.0,
            surface_pressure: None,
            wall_flux_spacing: None,
        }
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// The interior rows are the SPH Laplacian (3.37) over ρ0 and the surface is Dirichlet: with the
/// right-hand side made from the discrete Laplacian of a pressure that vanishes on the surface,
/// the solution is that pressure, to the solver's tolerance.
#[test]
fn solution_is_the_pressure_whose_laplacian_made_the_right_hand_side() {
    let (b, kind, surface, p_exact) = block();
    let ctx = b.ctx();
    let n = b.x.len();
    // (∇·v*)_i = Δt (∇²p)_i / ρ0, so that −∇²p/ρ0 = −(∇·v*)/Δt holds for p_exact.
    let div: Vec<f64> = (0..n)
        .map(|i| DT * laplacian_at(&ctx, i, &p_exact) / RHO0)
        .collect();
    let mut sys = PpeSystem::default();
    let zeros = vec![Vector2::zeros(); kind.len()];
    assemble(&ctx, &input(&kind, &surface, &div, &zeros), &mut sys);
    let dirichlet = surface.iter().filter(|s| **s).count();
    assert_eq!(sys.info.dirichlet, dirichlet);
    assert_eq!(sys.info.unknowns, n - dirichlet);
    assert_eq!(
        sys.info.pinned, None,
        "a Dirichlet ring makes the system regular"
    );
    let scale = p_exact.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let solvers: Vec<Box<dyn PressureSolver>> = vec![
        Box::new(DenseLu),
        Box::new(SparseLu::default()),
        Box::new(Bicgstab {
            tolerance: 1e-12,
            max_iterations: 1000,
        }),
    ];
    for mut s in solvers {
        let mut p = vec![0.0; sys.a.n];
        let info = s.solve(&sys, &mut p).unwrap();
        let on_rows: Vec<f64> = sys.particle_of.iter().map(|&i| p_exact[i]).collect();
        // Direct solves: rounding only (condition number × 1e-16 ≈ 1e-12 here); BiCGSTAB at
        // 1e-12 relative residual: the error is at most κ × 1e-12, κ ≈ 1e2 for this Laplacian.
        let err = max_diff(&p, &on_rows) / scale;
        assert!(
            err < 1e-9,
            "{}: relative error {err:e} ({info:?})",
            s.name()
        );
        assert!(
            info.residual < 1e-11,
            "{}: residual {:e}",
            s.name(),
            info.residual
        );
    }
}

/// The two fast solvers agree with each other to their tolerance on a system with walls:
/// a channel of fluid between wall and dummy rows, a free surface in the upper half.
#[test]
fn bicgstab_and_sparse_lu_agree_with_walls_and_a_surface() {
    let (particles, neighbours) = channel();
    let ctx = particles.ctx(QuinticSpline, H, channel_domain(), &neighbours, None);
    // The top fluid row is a free surface (as if the upper wall were not there).
    let surface: Vec<bool> = particles
        .x
        .iter()
        .zip(&particles.kind)
        .map(|(x, k)| *k == Kind::Fluid && x.y > 9.0 * DX)
        .collect();
    // A divergence pattern with structure in both directions.
    let div: Vec<f64> = particles
        .x
        .iter()
        .map(|x| (x.x * 300.0).sin() * (x.y * 200.0).cos())
        .collect();
    let mut sys = PpeSystem::default();
    let zeros = vec![Vector2::zeros(); particles.kind.len()];
    assemble(
        &ctx,
        &input(&particles.kind, &surface, &div, &zeros),
        &mut sys,
    );
    assert!(sys.info.wall > 0 && sys.info.interior > 0 && sys.info.dirichlet == 20);
    let tol = 1e-10;
    let mut p_lu = vec![0.0; sys.a.n];
    SparseLu::default().solve(&sys, &mut p_lu).unwrap();
    let mut p_it = vec![0.0; sys.a.n];
    let info = Bicgstab {
        tolerance: tol,
        max_iterations: 2000,
    }
    .solve(&sys, &mut p_it)
    .unwrap();
    let scale = p_lu.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    // κ(A) × tol bounds the relative error of the iterate; κ is below 1e4 for these sizes.
    let err = max_diff(&p_lu, &p_it) / scale;
    assert!(
        err < 1e-6,
        "relative difference {err:e} after {} iterations",
        info.iterations
    );
    // Wall rows hold the Shepard mean of the fluid pressures near them.
    let k = sys
        .particle_of
        .iter()
        .position(|&i| particles.kind[i] == Kind::Wall)
        .unwrap();
    assert!(p_lu[k].is_finite());
}

/// A closed periodic channel has no Dirichlet particle: one wall row is pinned and the matrix
/// is regular.
#[test]
fn closed_periodic_channel_is_pinned_and_regular() {
    let (particles, neighbours) = channel();
    let ctx = particles.ctx(QuinticSpline, H, channel_domain(), &neighbours, None);
    let surface = vec![false; particles.len()];
    let div: Vec<f64> = particles.x.iter().map(|x| (x.x * 314.159).sin()).collect();
    let mut sys = PpeSystem::default();
    let zeros = vec![Vector2::zeros(); particles.kind.len()];
    assemble(
        &ctx,
        &input(&particles.kind, &surface, &div, &zeros),
        &mut sys,
    );
    let pinned = sys.info.pinned.expect("no Dirichlet particle: pinned");
    // A boundary row is given up, not a fluid particle's divergence.
    assert_ne!(particles.kind[pinned], Kind::Fluid);
    let mut p = vec![0.0; sys.a.n];
    let info = SparseLu::default().solve(&sys, &mut p).unwrap();
    assert!(info.residual < 1e-10, "residual {:e}", info.residual);
    assert_eq!(p[sys.row_of[pinned]], 0.0);
}

/// The sparse LU reuses its symbolic factorisation when the pattern repeats, and only then.
#[test]
fn sparse_lu_reuses_the_symbolic_factorisation_for_the_same_pattern() {
    let sys = block_system(|_| ());
    let mut lu = SparseLu::default();
    let mut p = vec![0.0; sys.a.n];
    assert!(!lu.solve(&sys, &mut p).unwrap().symbolic_reused);
    assert!(lu.solve(&sys, &mut p).unwrap().symbolic_reused);
    // A different pattern (one more Dirichlet particle) factorises afresh.
    let sys2 = block_system(|surface| {
        let k = surface.iter().position(|s| !s).unwrap();
        surface[k] = true;
    });
    let mut p2 = vec![0.0; sys2.a.n];
    assert!(!lu.solve(&sys2, &mut p2).unwrap().symbolic_reused);
}

/// A BiCGSTAB that cannot reach its tolerance says so, with the residual it reached.
#[test]
fn bicgstab_reports_non_convergence() {
    let sys = block_system(|_| ());
    let mut p = vec![0.0; sys.a.n];
    let err = Bicgstab {
        tolerance: 1e-14,
        max_iterations: 2,
    }
    .solve(&sys, &mut p)
    .unwrap_err();
    match &err {
        SolveError::NoConvergence { residual, .. } => assert!(*residual > 1e-14),
        other => panic!("expected NoConvergence, got {other:?}"),
    }
    assert!(err.to_string().contains("solver.ppe.tolerance"));
}

/// Warm start: BiCGSTAB started from the solution stops at once.
#[test]
fn bicgstab_warm_start_from_the_solution_needs_no_iterations() {
    let sys = block_system(|_| ());
    let mut solver = Bicgstab {
        tolerance: 1e-8,
        max_iterations: 1000,
    };
    let mut p = vec![0.0; sys.a.n];
    let cold = solver.solve(&sys, &mut p).unwrap();
    let warm = solver.solve(&sys, &mut p).unwrap();
    assert!(
        cold.iterations > 5,
        "cold start: {} iterations",
        cold.iterations
    );
    assert!(
        warm.iterations <= 1,
        "warm start: {} iterations",
        warm.iterations
    );
}

/// The wall rows carry the Neumann condition ∂p/∂n = ρ v*·n/Δt: with the uniform predicted
/// velocity v* = −g Δt of a fluid at rest under gravity and no divergence, the solution is the hydrostatic
/// pressure p = ρ g (y_pin − y), exact on the lattice (the Laplacian of a linear field vanishes
/// where the support is full, and the wall rows continue a linear field exactly).
#[test]
fn wall_rows_carry_the_normal_pressure_gradient() {
    let g = 9.81;
    let channel = GravityChannel::new(g);
    let (particles, neighbours) = (&channel.particles, &channel.neighbours);
    let ctx = particles.ctx(QuinticSpline, H, channel_domain(), neighbours, None);
    let input = channel.input();
    let n = particles.len();
    let mut sys = PpeSystem::default();
    assemble(&ctx, &input, &mut sys);
    let pin = sys.info.pinned.expect("closed channel");
    let mut p = vec![0.0; sys.a.n];
    SparseLu::default().solve(&sys, &mut p).unwrap();
    let y_pin = particles.x[pin].y;
    let scale = RHO0 * g * 10.0 * DX;
    let err = sys
        .particle_of
        .iter()
        .zip(&p)
        .map(|(&i, p)| (p - RHO0 * g * (y_pin - particles.x[i].y)).abs())
        .fold(0.0, f64::max)
        / scale;
    // Exact up to rounding (direct solve, κ(A) × 1e-16 ≈ 1e-12).
    assert!(err < 1e-9, "relative error {err:e}");
    // Without the Neumann term the walls would hold the fluid's pressure: a visible error.
    let zero = vec![Vector2::zeros(); n];
    let mut sys0 = PpeSystem::default();
    assemble(
        &ctx,
        &PpeInput {
            v_star: &zero,
            ..input
        },
        &mut sys0,
    );
    let mut p0 = vec![0.0; sys0.a.n];
    SparseLu::default().solve(&sys0, &mut p0).unwrap();
    assert!(
        p0.iter().all(|v| v.abs() < 1e-9 * scale),
        "no forcing: p = 0"
    );
}

/// A zero right-hand side from a zero start: BiCGSTAB has nothing to reduce (0 < 0 is false, and
/// its first step divides 0 by 0). The answer must still be the exact p = 0, finite, never NaN
/// (a breakdown falls back to sparse LU).
#[test]
fn bicgstab_on_a_zero_right_hand_side_returns_zero() {
    let mut sys = block_system(|_| ());
    sys.rhs.iter_mut().for_each(|b| *b = 0.0);
    sys.abs_tolerance = 0.0;
    let mut p = vec![0.0; sys.a.n];
    let info = Bicgstab {
        tolerance: 1e-8,
        max_iterations: 100,
    }
    .solve(&sys, &mut p)
    .unwrap();
    assert!(p.iter().all(|v| *v == 0.0), "p = 0 exactly ({info:?})");
}

/// `solver.ppe.wall_flux = "over-wall"` where the walls go on (the closed channel under gravity
/// above): every fluid neighbour is over the wall, and the system is the same to the last bit.
#[test]
fn over_wall_flux_changes_nothing_where_the_walls_go_on() {
    let channel = GravityChannel::new(9.81);
    let ctx = channel.particles.ctx(
        QuinticSpline,
        H,
        channel_domain(),
        &channel.neighbours,
        None,
    );
    let support = channel.input();
    let over = PpeInput {
        wall_flux_spacing: Some(DX),
        ..support
    };
    let (mut a, mut b) = (PpeSystem::default(), PpeSystem::default());
    assemble(&ctx, &support, &mut a);
    assemble(&ctx, &over, &mut b);
    assert!(a.info.wall > 0, "no wall rows");
    assert!(a.rhs.iter().any(|r| *r != 0.0), "no Neumann data");
    assert_eq!(a.a, b.a);
    assert_eq!(a.rhs, b.rhs);
}

/// A wall that ends, as the die's walls do at the exit lip: a 40 × 10 fluid lattice over four
/// boundary layers that stop at x = 20 dx. The fluid past the wall's end moves away from the
/// wall's plane (`v* = (0, V)` there, as an extrudate swelling; at rest over the wall). Every
/// fluid neighbour in the support (`"support"`) gives the end columns' wall rows a Neumann
/// right-hand side of order `ρ0 V h/Δt`; only the fluid over the wall (`"over-wall"`) gives
/// none, since none of it moves.
#[test]
fn over_wall_flux_leaves_out_the_fluid_past_a_walls_end() {
    let origin = Vector2::new(0.5 * DX, 0.5 * DX);
    let mut x = rectangular(0..=39, 0..=9, DX, DX, origin);
    let n_fluid = x.len();
    x.extend(rectangular(0..=19, -4..=-1, DX, DX, origin));
    let n = x.len();
    let kind: Vec<Kind> = (0..n)
        .map(|i| match i {
            _ if i < n_fluid => Kind::Fluid,
            _ if x[i].y > -DX => Kind::Wall,
            _ => Kind::Dummy,
        })
        .collect();
    let b = ParticleBlock::new(QuinticSpline, 1.6 * DX, Domain::open(), x, DX * DX, RHO0).unwrap();
    let ctx = b.ctx();
    let normal: Vec<Vector2<f64>> = (0..n)
        .map(|i| match kind[i] {
            Kind::Fluid => Vector2::zeros(),
            _ => Vector2::new(0.0, 1.0),
        })
        .collect();
    let speed = 0.05;
    let v_star: Vec<Vector2<f64>> = (0..n)
        .map(|i| match kind[i] {
            Kind::Fluid if b.x[i].x > 20.0 * DX => Vector2::new(0.0, speed),
            _ => Vector2::zeros(),
        })
        .collect();
    // The wall's extent as the last column and a middle column see it.
    let (mut last, mut middle) = (None, None);
    for i in n_fluid..n {
        let e = wall_extent(&ctx, &kind, normal[i], i, DX);
        if (b.x[i].x - 19.5 * DX).abs() < 1e-12 {
            // The last particle's column: the wall ends half a spacing past it, on the side of
            // +x, which is −t for the tangent t = (−n_y, n_x) = (−1, 0).
            assert_eq!(e.0, Vector2::new(-1.0, 0.0));
            assert!((e.1 + 0.5 * DX).abs() < 1e-15, "end at {:e}", e.1);
            last = Some(e);
        }
        if (b.x[i].x - 10.5 * DX).abs() < 1e-12 {
            middle = Some(e);
        }
    }
    let (last, middle) = (last.unwrap(), middle.unwrap());
    assert_eq!(last.2, f64::INFINITY);
    assert_eq!((middle.1, middle.2), (f64::NEG_INFINITY, f64::INFINITY));
    let surface = vec![false; n];
    let div = vec![0.0; n];
    let support = PpeInput {
        kind: &kind,
        surface: &surface,
        div: &div,
        v_star: &v_star,
        normal: &normal,
        dt: DT,
        rho0: RHO0,
        volume_tolerance: 0.0,
        surface_pressure: None,
        wall_flux_spacing: None,
    };
    let over = PpeInput {
        wall_flux_spacing: Some(DX),
        ..support
    };
    let (mut a, mut c) = (PpeSystem::default(), PpeSystem::default());
    assemble(&ctx, &support, &mut a);
    assemble(&ctx, &over, &mut c);
    assert_eq!(
        a.a, c.a,
        "the matrix is the same; only the Neumann data differ"
    );
    // A wall row's right-hand side over its diagonal: its Neumann data as a pressure [Pa].
    let wall_rhs = |sys: &PpeSystem| -> f64 {
        let diag = sys.a.diagonal();
        sys.particle_of
            .iter()
            .enumerate()
            .filter(|(_, &i)| kind[i] != Kind::Fluid)
            .map(|(r, _)| (sys.rhs[r] / diag[r]).abs())
            .fold(0.0, f64::max)
    };
    // The scale of the support's Neumann data, ρ0 V h/Δt [Pa].
    let scale = RHO0 * speed * 1.6 * DX / DT;
    let (with_all, with_over) = (wall_rhs(&a) / scale, wall_rhs(&c) / scale);
    // Measured 0.589 (the end column's wall particle, whose support reaches 4.8 dx past the
    // wall's end); the bound, a tenth of it, tells the two apart.
    assert!(with_all > 0.05, "support: {with_all:e}");
    assert_eq!(with_over, 0.0, "over-wall: {with_over:e}");
}

/// With `surface_pressure`, the free-surface particles' known pressures enter their neighbours'
/// rows: the right-hand side made from the discrete Laplacian of a pressure that does not vanish
/// on the surface, with that pressure given there, has that pressure as its solution (sparse LU,
/// to rounding: 1e-9 of the largest). Without it the ring is held at 0 and the solution is off by
/// the ring's pressure (more than 10 % of the largest: not vacuous).
#[test]
fn known_surface_pressures_are_dirichlet_data() {
    let (b, kind, surface, p_exact) = block();
    let ctx = b.ctx();
    let n = b.x.len();
    let p_full: Vec<f64> =
        b.x.iter()
            .zip(&p_exact)
            .map(|(q, p)| p + 3e4 + 2e6 * q.x - 1e6 * q.y)
            .collect();
    let div: Vec<f64> = (0..n)
        .map(|i| DT * laplacian_at(&ctx, i, &p_full) / RHO0)
        .collect();
    let zeros = vec![Vector2::zeros(); n];
    let solve = |known: Option<&[f64]>| {
        let mut sys = PpeSystem::default();
        let input = PpeInput {
            surface_pressure: known,
            wall_flux_spacing: None,
            ..input(&kind, &surface, &div, &zeros)
        };
        assemble(&ctx, &input, &mut sys);
        let mut p = vec![0.0; sys.a.n];
        SparseLu::default().solve(&sys, &mut p).unwrap();
        let exact: Vec<f64> = sys.particle_of.iter().map(|&i| p_full[i]).collect();
        max_diff(&p, &exact)
    };
    let scale = p_full.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let with = solve(Some(&p_full));
    let without = solve(None);
    assert!(
        with < 1e-9 * scale,
        "with the surface's pressures: {with:e} of {scale:e}"
    );
    assert!(without > 0.1 * scale, "held at 0: {without:e} of {scale:e}");
}

/// `solve_columns` gives every column the bits of its own `solve`, for sparse LU (one
/// factorisation for both), BiCGSTAB (side by side) and dense LU (the default, one after the
/// other), and reports what the separate solves would.
#[test]
fn solving_columns_together_gives_the_bits_of_separate_solves() {
    let sys = block_system(|_| ());
    let n = sys.a.n;
    let rhs: Vec<Vec<f64>> = vec![
        sys.rhs.clone(),
        (0..n).map(|r| ((r * 13) % 7) as f64 - 3.0).collect(),
    ];
    let solvers: Vec<Box<dyn Fn() -> Box<dyn PressureSolver>>> = vec![
        Box::new(|| Box::new(SparseLu::default())),
        Box::new(|| {
            Box::new(Bicgstab {
                tolerance: 1e-10,
                max_iterations: 2000,
            })
        }),
        Box::new(|| Box::new(DenseLu)),
    ];
    for make in solvers {
        let mut separate = make();
        let mut singles = vec![];
        for b in &rhs {
            let one = PpeSystem {
                a: sys.a.clone(),
                rhs: b.clone(),
                ..Default::default()
            };
            let mut p = vec![0.0; n];
            let info = separate.solve(&one, &mut p).unwrap();
            singles.push((p, info));
        }
        let mut together = make();
        let mut lin = PpeSystem {
            a: sys.a.clone(),
            rhs: vec![7.0; n],
            ..Default::default()
        };
        let mut x = vec![vec![0.0; n]; 2];
        let infos = together.solve_columns(&mut lin, &rhs, &mut x).unwrap();
        let name = together.name();
        assert_eq!(infos.len(), 2, "{name}");
        assert_eq!(
            lin.rhs,
            vec![7.0; n],
            "{name}: the system's own right-hand side is kept"
        );
        for k in 0..2 {
            assert_eq!(infos[k], singles[k].1, "{name}, column {k}");
            assert!(
                x[k].iter()
                    .zip(&singles[k].0)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{name}, column {k}: different bits"
            );
            assert!(
                singles[k].0.iter().any(|v| *v != 0.0),
                "{name}: a non-trivial solution"
            );
        }
    }
}

/// The 1-D Laplacian `tridiag(−1, 2, −1)` of `n` unknowns, with the right-hand side its first
/// eigenvector `sin(π (i + 1)/(n + 1))`: from zero, BiCGSTAB's first Krylov space holds the
/// solution (`b/λ₁`), while a start with every eigenvector in its error needs about `n`
/// iterations.
fn eigenvector_system(n: usize) -> PpeSystem {
    let (mut row_ptr, mut col, mut val) = (vec![0], vec![], vec![]);
    for i in 0..n {
        for (j, v) in [(i.wrapping_sub(1), -1.0), (i, 2.0), (i + 1, -1.0)] {
            if j < n {
                col.push(j);
                val.push(v);
            }
        }
        row_ptr.push(col.len());
    }
    let rhs = (0..n)
        .map(|i| (std::f64::consts::PI * (i + 1) as f64 / (n + 1) as f64).sin())
        .collect();
    PpeSystem {
        a: Csr {
            n,
            row_ptr,
            col,
            val,
        },
        rhs,
        ..Default::default()
    }
}

/// A warm start that reaches the iteration limit is solved again from zero, and flagged, with
/// the iterations of both attempts; from zero, or where the zero start fails as well, nothing is
/// hidden.
#[test]
fn a_warm_start_that_reaches_the_limit_is_solved_again_from_zero() {
    let sys = eigenvector_system(40);
    let n = sys.a.n;
    let mut solver = Bicgstab {
        tolerance: 1e-10,
        max_iterations: 3,
    };
    // From zero: converged within the limit, no restart.
    let mut cold = vec![0.0; n];
    let c = solver.solve(&sys, &mut cold).unwrap();
    assert!(!c.restarted && c.iterations <= 3, "{c:?}");
    // From a start with every eigenvector in its error: the limit, then the zero start.
    let start: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
    let mut warm = start.clone();
    let w = solver.solve(&sys, &mut warm).unwrap();
    assert!(w.restarted, "{w:?}");
    assert_eq!(w.iterations, 3 + c.iterations);
    assert_eq!(
        warm, cold,
        "the restart is the zero start's solve, bit for bit"
    );
    assert!(w.residual <= 1e-10, "{w:?}");
    // Negative control: the restart does not hide a solve that fails from zero as well.
    let mut sys_hard = eigenvector_system(40);
    sys_hard.rhs = start.iter().map(|v| v + 0.5).collect();
    let mut x = start.clone();
    match solver.solve(&sys_hard, &mut x) {
        Err(SolveError::NoConvergence { iterations, .. }) => assert_eq!(iterations, 6),
        other => panic!("expected NoConvergence after the restart, got {other:?}"),
    }
}
