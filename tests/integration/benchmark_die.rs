//! The benchmark die (`scenes/die-swell-benchmark.toml`): a short run feeds the die at the mean
//! velocity through the inflow buffer, writes the die outputs with the smoothed swell, and does
//! not depend on the thread count. (Its keys' validation is in `scene_validation.rs`; the
//! smoothed measure's accuracy on a lattice jet is a unit test of `observe`.)

use swellsph::run::Summary;
use swellsph::scene::Scene;

use crate::common;

/// The benchmark die at ny = 10 (dx = 1 mm, 50 columns in the die) for `t_end`, with the scene
/// keys `extra` as well.
fn short_run(
    tag: &str,
    threads: usize,
    t_end: f64,
    extra: &[&str],
) -> (Summary, std::path::PathBuf) {
    let mut sets: Vec<String> = [
        "resolution.ny=10".to_string(),
        format!("time.t_end={t_end}"),
        "output.vtk=false".to_string(),
    ]
    .to_vec();
    sets.extend(extra.iter().map(|s| s.to_string()));
    let scene = Scene::load("die-swell-benchmark", &sets).expect("valid");
    common::run_quiet(&scene, &format!("bench-{tag}"), threads)
}

#[test]
fn the_benchmark_die_is_fed_at_its_mean_velocity_and_writes_the_smoothed_swell() {
    // 60 ms: the front (moving at about U = 1 m/s from the exit at 0.05 m) has passed the first
    // plateau stations (from 0.09 m on) but not the last (0.13 m).
    let (s, dir) = short_run("outputs", 2, 0.06, &[]);
    assert_eq!(s.status, "ok");
    assert_eq!(s.solver, "wsph");
    let die = s.die.as_ref().expect("die results");
    // The body force is the Poiseuille force of U = 1 m/s: 12 η U/(ρ H²) = 1200 N/kg, fixed.
    assert!((die.body_force - 1200.0).abs() < 1e-9, "{}", die.body_force);
    assert!(die.inserted > 0, "the buffer fed the die");
    // The inlet carries ρ U H = 10 kg/(m s): the rows of the developed profile 6U y(H − y)/H²
    // at y = (k + ½)H/ny give U (1 + 1/(2 ny²)) = +0.5 % at ny = 10, and the slab reading
    // scatters by a few per cent (observers), so 3 %.
    let q = die.mass_flux_inlet;
    assert!(
        (q / 10.0 - 1.0).abs() < 0.03,
        "inlet mass flux {q} kg/(m s)"
    );
    // The front has not passed the last station: no final swell, and no volume swell, whose
    // window (the first station to the last) is not filled.
    let sw = s.swell_ratio.as_ref().expect("swell ratios");
    assert_eq!(sw.final_swell, None);
    assert_eq!(sw.volume, None);
    let swell = std::fs::read_to_string(dir.join("swell.csv")).unwrap();
    let mut lines = swell.lines();
    assert_eq!(lines.next(), Some("t,x,ratio,mean,smoothed"));
    // At the first plateau station (x = 0.09 m), which the front passed about 20 ms before the
    // end: both measures see the extrudate, and over the last ten samples the smoothed one
    // scatters less than the outermost particles' (which jump with the particle columns that
    // enter and leave the station box: by ±8 % at ny = 10, measured 2026-12-18).
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let at: Vec<&Vec<f64>> = rows.iter().filter(|r| (r[1] - 0.09).abs() < 1e-9).collect();
    assert!(
        at.len() >= 10,
        "the first plateau station has {} samples",
        at.len()
    );
    let last = &at[at.len() - 10..];
    let spread = |k: usize| {
        let v: Vec<f64> = last.iter().map(|r| r[k]).collect();
        assert!(
            v.iter().all(|x| x.is_finite()),
            "column {k} not measured: {v:?}"
        );
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let (rows_spread, smoothed_spread) = (spread(2), spread(4));
    assert!(
        smoothed_spread < 0.5 * rows_spread,
        "smoothed spread {smoothed_spread} against the rows' {rows_spread}"
    );
    let (r, c) = (last[9][2], last[9][4]);
    assert!((c - r).abs() < rows_spread, "smoothed {c} against rows {r}");
}

/// At ny = 30 the inflow buffer (ten columns, 3.3 mm) is shorter than the inlet slab's upstream
/// half (H/2 = 5 mm): the slab ends at the buffer, and the inlet still reads ρ U H = 10 kg/(m s)
/// within the 3 % of the ny = 10 test (a slab past the buffer's end read 7.5 at ny = 40, and
/// would read about 8.3 here).
#[test]
fn the_inlet_flux_is_read_where_the_buffer_is_shorter_than_the_slab() {
    let (s, _) = short_run(
        "inlet30",
        2,
        2e-3,
        &["resolution.ny=30", "forcing.initial_velocity=developed"],
    );
    let q = s.die.as_ref().expect("die results").mass_flux_inlet;
    assert!(
        (q / 10.0 - 1.0).abs() < 0.03,
        "inlet mass flux {q} kg/(m s)"
    );
}

#[test]
fn the_benchmark_die_does_not_depend_on_the_thread_count() {
    let (a, da) = short_run("threads1", 1, 4e-3, &[]);
    let (b, db) = short_run("threads2", 2, 4e-3, &[]);
    assert_eq!(a.steps, b.steps);
    same_bytes(&da, &db, &["history.csv", "swell.csv", "particles.csv"]);
}

/// Each of `files` is written, and the same, in the runs `da` (one thread) and `db` (two).
fn same_bytes(da: &std::path::Path, db: &std::path::Path, files: &[&str]) {
    for f in files {
        let (x, y) = (
            std::fs::read(da.join(f)).unwrap(),
            std::fs::read(db.join(f)).unwrap(),
        );
        assert!(
            !x.is_empty() && x == y,
            "{f} differs between 1 and 2 threads"
        );
    }
}

/// ISPH with the multigrid-preconditioned pressure solve: the same bytes on one thread and on
/// two (the hierarchy's setup and cycle by fixed chunks), and the solve is the multigrid one.
#[test]
fn the_multigrid_isph_die_does_not_depend_on_the_thread_count() {
    let extra = [
        "solver.kind=isph",
        "solver.ppe.preconditioner=amg",
        "fluid.viscosity=1",
        "forcing.initial_velocity=developed",
    ];
    let (a, da) = short_run("amg1", 1, 2e-3, &extra);
    let (b, db) = short_run("amg2", 2, 2e-3, &extra);
    let ppe = a.ppe.as_ref().expect("an ISPH run");
    assert_eq!(ppe.method, "bicgstab-amg");
    assert!(ppe.solves > 10 && ppe.fallbacks == 0, "{ppe:?}");
    assert_eq!(a.steps, b.steps);
    same_bytes(&da, &db, &["history.csv", "ppe.csv", "particles.csv"]);
}

#[test]
fn the_developed_start_gives_the_die_the_inflow_profile() {
    use swellsph::fluid::Newtonian;
    use swellsph::kernel::QuinticSpline;
    use swellsph::particles::Kind;
    let load = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scene::load("die-swell-benchmark", &sets).expect("valid")
    };
    let law = Newtonian { mu: 10.0 };
    let rest = swellsph::run::scene_solver(&load(&["resolution.ny=10"]), QuinticSpline, law);
    let scene = load(&["resolution.ny=10", "forcing.initial_velocity=developed"]);
    let dev = swellsph::run::scene_solver(&scene, QuinticSpline, law);
    let (p, p0) = (&dev.particles, &rest.particles);
    let (u, w) = (scene.forcing.mean_velocity, scene.geometry.width);
    let (mut moving, mut flux) = (0, 0.0);
    for i in 0..p.len() {
        assert_eq!(
            p0.v[i],
            nalgebra::Vector2::zeros(),
            "the default start is at rest"
        );
        match p.kind[i] {
            Kind::Fluid | Kind::Inflow => {
                let y = p.x[i].y;
                assert_eq!(p.v[i].y, 0.0);
                assert!((p.v[i].x - 6.0 * u * y * (w - y) / (w * w)).abs() <= 1e-12);
                moving += 1;
                if p.kind[i] == Kind::Fluid && p.x[i].x < 1e-3 {
                    flux += p.v[i].x * scene.derived().dy;
                }
            }
            _ => assert_eq!(p.v[i], nalgebra::Vector2::zeros(), "walls at rest"),
        }
    }
    assert!(moving > 500, "{moving} moving particles");
    // The first column's flux: the midpoint rule on ny = 10 rows of the parabola gives
    // U H (1 + 1/(2 ny²)) = 1.005 U H.
    assert!(
        (flux / (u * w) - 1.005).abs() <= 1e-9,
        "flux {} U H",
        flux / (u * w)
    );
}
