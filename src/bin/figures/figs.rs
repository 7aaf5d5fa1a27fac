//! The figures, in thesis order. Each reads run outputs (through [`Ctx`]) or evaluates the
//! library's own operators, and writes one or more PNGs.

use crate::data::{scene_of, Table};
use crate::plot::{colour, draw_panels, draw_scatters, short, Mark, Panel, Scatter, Series};
use crate::Ctx;
use nalgebra::Vector2;
use swellsph::analytic::{channel_second_order, poiseuille_transient};
use swellsph::cache::CachedRun;
use swellsph::kernel::{CubicSpline, Kernel, QuinticSpline, WendlandC2};

/// A curve: (x, y) points.
type Points = Vec<(f64, f64)>;

/// Values at particles: (x, y, value).
type Values = Vec<(f64, f64, f64)>;

/// A figure: its name (the PNG's stem), what it shows, and how to make it.
pub struct Figure {
    /// Name, e.g. `fig4_4_poiseuille`.
    pub name: &'static str,
    /// One line on what it shows.
    pub what: &'static str,
    /// The PNGs it writes (stems).
    pub files: &'static [&'static str],
    /// Draws it.
    pub make: fn(&Ctx) -> Result<(), String>,
}

/// Every figure, in thesis order.
pub fn all() -> Vec<Figure> {
    vec![
        Figure { name: "fig3_1_kernels", what: "quintic, cubic and Wendland C2 kernels and their derivatives (thesis fig. 3-1)", files: &["fig3_1_kernels"], make: fig3_1 },
        Figure { name: "fig3_36_second_derivative", what: "lattice error of the second-derivative operator (3.36) against h/dx, right and wrong coefficients (C6)", files: &["fig3_36_second_derivative"], make: fig3_36 },
        Figure { name: "fig4_4_poiseuille", what: "transient Poiseuille profiles at the five times against the series (thesis fig. 4-4, C10)", files: &["fig4_4_poiseuille"], make: fig4_4 },
        Figure { name: "fig4_5_channel", what: "second-order channel: vx, Txy, Txx against the analytic profiles (thesis fig. 4-5, C11)", files: &["fig4_5_channel"], make: fig4_5 },
        Figure { name: "fig4_6_forms", what: "the eight constitutive forms, particles coloured by N1 (thesis fig. 4-6, C14)", files: &["fig4_6_forms"], make: fig4_6 },
        Figure { name: "fig4_7_cases", what: "stress-divergence Cases 1–4, particles coloured by N1, and profiles at x = 0.185 m (thesis figs. 4-7, 4-8, C15)", files: &["fig4_7_cases", "fig4_8_cases_profiles"], make: fig4_7 },
        Figure { name: "fig4_9_contraction", what: "swelling (Ψ1 < 0) against contraction (Ψ1 > 0) (thesis figs. 4-9, 4-10, C16)", files: &["fig4_9_contraction", "fig4_10_contraction_surface"], make: fig4_9 },
        Figure { name: "fig4_11_velocity", what: "low against high extrusion velocity (thesis figs. 4-11, 4-12, C17)", files: &["fig4_11_velocity", "fig4_12_velocity_surface"], make: fig4_11 },
        Figure { name: "fig4_13_de_sweep", what: "Table 4-1 De sweeps at Re = 5 and 10: particles, swell against De, stress profiles (thesis figs. 4-13, 4-14, 4-15, C18–C20)", files: &["fig4_13_de_sweep_re5", "fig4_15_stress_profiles_re5", "fig4_13_de_sweep_re10", "fig4_15_stress_profiles_re10", "fig4_14_swell_vs_de"], make: fig4_13 },
        Figure { name: "fig4_16_wsph_isph", what: "WSPH against ISPH on the default die: free surfaces and particles (thesis figs. 4-16, 4-17, C22)", files: &["fig4_16_wsph_isph_surface", "fig4_17_wsph_isph_particles"], make: fig4_16 },
        Figure { name: "bench_viscous_term", what: "benchmark die (ny = 10, Re = 1): the smoothed swell along the extrudate and the particles, full-stress viscous term against the Laplacian (C28)", files: &["bench_viscous_term_swell", "bench_viscous_term_particles"], make: bench_viscous_term },
        Figure { name: "bench_ladder", what: "benchmark die, Newtonian: the final smoothed swell against 1/ny for the scene (WSPH, Antuono δ-SPH) at Re = 0.1, 1, 5, 10 with each Richardson extrapolation and its grid-convergence index; the same at Re = 1 and 0.1 with Molteni–Colagrossi δ-SPH and ISPH; the swell against Re per level with the extrapolations and ISPH; the planar creeping-flow 1.19 (from verification/benchmark-ladder.csv)", files: &["bench_ladder"], make: bench_ladder },
        Figure { name: "stability_map", what: "largest De (and |Ψ1|) reaching steady swell: WSPH and ISPH, DA/Dt lagged and semi-implicit, Re = 5 and 10, by bisection (C20, C20b, C21; from verification/stability-map.csv)", files: &["stability_map"], make: stability_map },
        Figure { name: "work_precision", what: "Poiseuille work against error: wall time and particle spacing against the profile error, WSPH and ISPH, three kernels (from verification/work-precision.csv)", files: &["work_precision"], make: work_precision },
    ]
}

// ---------------------------------------------------------------------------------------------
// Kernels and operators (no runs).

fn fig3_1(ctx: &Ctx) -> Result<(), String> {
    fn curves<K: Kernel>(k: K, n: usize) -> (Points, Points) {
        let top = k.support();
        let s: Vec<f64> = (0..=n).map(|i| top * i as f64 / n as f64).collect();
        // h = 1: W h² and (dW/dr) h³ as functions of q = r/h.
        (
            s.iter().map(|&q| (q, k.w(q, 1.0))).collect(),
            s.iter().map(|&q| (q, k.dw_dr(q, 1.0))).collect(),
        )
    }
    let (qw, qd) = curves(QuinticSpline, 300);
    let (cw, cd) = curves(CubicSpline, 300);
    let (ww, wd) = curves(WendlandC2, 300);
    let panels = [
        Panel::new("Kernel W (2D, h = 1)", "q = r/h [–]", "W h² [–]")
            .with(Series::new("quintic (thesis)", qw, Mark::Line, colour(0)))
            .with(Series::new("cubic", cw, Mark::Line, colour(1)))
            .with(Series::new("Wendland C2", ww, Mark::Line, colour(2))),
        Panel::new("Radial derivative dW/dr", "q = r/h [–]", "(dW/dr) h³ [–]")
            .with(Series::new("quintic (thesis)", qd, Mark::Line, colour(0)))
            .with(Series::new("cubic", cd, Mark::Line, colour(1)))
            .with(Series::new("Wendland C2", wd, Mark::Line, colour(2))),
    ];
    draw_panels(
        &ctx.png("fig3_1_kernels"),
        "Fig. 3-1: smoothing kernels",
        &panels,
        2,
        (620, 460),
    )?;
    Ok(())
}

fn fig3_36(ctx: &Ctx) -> Result<(), String> {
    // Interior particle of a square lattice (dx = 1), off the origin; the worst component
    // error over the Hessians of x², xy and y² relative to their largest exact component.
    let error = |ratio: f64, coeff: f64| {
        let centre = Vector2::new(0.3, 0.2);
        swellsph::lattice::hessian_error(QuinticSpline, 1.0, 1.0, ratio, centre, coeff).0
    };
    let ratios: Vec<f64> = (0..=14).map(|k| 1.2 + 0.15 * k as f64).collect();
    let line = |coeff: f64| -> Vec<(f64, f64)> {
        ratios
            .iter()
            .map(|&r| (r.log10(), error(r, coeff).log10()))
            .collect()
    };
    let panels = [Panel::new(
        "Second derivative (3.36) on a square lattice, quintic kernel",
        "log10(h/dx) [–]",
        "log10(max relative Hessian error) [–]",
    )
    .with(Series::new(
        "coefficient 4 (c − 2c1 = 1/4)",
        line(4.0),
        Mark::LineDots,
        colour(0),
    ))
    .with(Series::new(
        "coefficient 5 (the 3D value)",
        line(5.0),
        Mark::LineDots,
        colour(1),
    ))
    .with(Series::new(
        "coefficient 12/5 (c = 1/2 with c1 = 1/24)",
        line(12.0 / 5.0),
        Mark::LineDots,
        colour(2),
    ))];
    draw_panels(
        &ctx.png("fig3_36_second_derivative"),
        "Second-derivative operator: only the coefficient 4 converges (claims C6a–C6e)",
        &panels,
        1,
        (900, 560),
    )?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Channels.

fn fig4_4(ctx: &Ctx) -> Result<(), String> {
    let run = ctx.run("poiseuille-newtonian", &[])?;
    let scene = scene_of(&run.dir)?;
    let t = Table::read(&run.dir.join("profiles.csv"))?;
    let (f, nu, height) = (
        scene.forcing.body_force,
        scene.fluid.viscosity / scene.fluid.density,
        scene.geometry.width,
    );
    let mut times: Vec<f64> = t.column("t")?;
    times.dedup();
    let mut panel = Panel::new(
        "vx(y) at the output times: SPH (dots) and the series (4.3) (lines)",
        "y [m]",
        "vx [m/s]",
    );
    for (k, &tk) in times.iter().enumerate() {
        let pts = t.pairs("y", "vx", |r| (r[0] - tk).abs() < 1e-12)?;
        let series: Vec<(f64, f64)> = (0..=100)
            .map(|i| {
                let y = height * i as f64 / 100.0;
                (y, poiseuille_transient(y, tk, f, nu, height, 200))
            })
            .collect();
        panel.series.push(Series::new(
            format!("t = {tk} s"),
            pts,
            Mark::Dots,
            colour(k),
        ));
        panel
            .series
            .push(Series::new("", series, Mark::Line, colour(k)));
    }
    draw_panels(
        &ctx.png("fig4_4_poiseuille"),
        &format!(
            "Fig. 4-4: transient Poiseuille flow, {} × {} particles, {} kernel (claim C10)",
            scene.resolution.nx,
            scene.resolution.ny,
            kernel_name(&scene)
        ),
        &[panel],
        1,
        (900, 600),
    )?;
    Ok(())
}

fn kernel_name(scene: &swellsph::scene::Scene) -> String {
    format!("{:?}", scene.resolution.kernel).to_lowercase()
}

fn fig4_5(ctx: &Ctx) -> Result<(), String> {
    let run = ctx.run("channel-second-order-coarse", &[])?;
    let scene = scene_of(&run.dir)?;
    let t = Table::read(&run.dir.join("profiles.csv"))?;
    let t_final = t.column("t")?.into_iter().fold(f64::NEG_INFINITY, f64::max);
    let fl = &scene.fluid;
    let psi2 = fl.psi2_ratio * fl.psi1;
    let h = scene.geometry.width;
    let exact = |y: f64| {
        channel_second_order(
            y,
            fl.density,
            scene.forcing.body_force,
            fl.viscosity,
            fl.psi1,
            psi2,
            h,
        )
    };
    let ys: Vec<f64> = (0..=100).map(|i| h * i as f64 / 100.0).collect();
    let last = |r: &[f64]| (r[0] - t_final).abs() < 1e-12;
    let mut panels = vec![];
    for (col, k, title, unit) in [
        ("vx", 0, "Velocity vx", "vx [m/s]"),
        ("txy", 1, "Shear stress Txy", "Txy [Pa]"),
        ("txx", 2, "Normal stress Txx", "Txx [Pa]"),
    ] {
        panels.push(
            Panel::new(title, "y [m]", unit)
                .with(Series::new(
                    "SPH",
                    t.pairs("y", col, last)?,
                    Mark::Dots,
                    colour(0),
                ))
                .with(Series::new(
                    "analytic",
                    ys.iter().map(|&y| (y, exact(y)[k])).collect(),
                    Mark::Line,
                    colour(1),
                )),
        );
    }
    draw_panels(
        &ctx.png("fig4_5_channel"),
        &format!(
            "Fig. 4-5: second-order fluid (form {:?}) in a channel, Ψ1 = {} Pa s², {} × {}, t = {:.4} s (claim C11)",
            fl.form, fl.psi1, scene.resolution.nx, scene.resolution.ny, t_final
        ),
        &panels,
        3,
        (520, 440),
    )?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Die swell.

/// A run's particles for a plot coloured by N1 = Txx − Tyy: (coloured, walls).
fn particles_n1(run: &CachedRun) -> Result<(Values, Points), String> {
    let t = Table::read(&run.dir.join("particles.csv"))?;
    let (x, y, kind, txx, tyy) = (
        t.col("x")?,
        t.col("y")?,
        t.col("kind")?,
        t.col("txx")?,
        t.col("tyy")?,
    );
    let mut fluid = vec![];
    let mut walls = vec![];
    for r in &t.rows {
        // Kind codes of particles.csv: 0 fluid, 1 wall, 2 dummy, 3 inflow buffer, 4 surface.
        if r[kind] == 1.0 || r[kind] == 2.0 {
            walls.push((r[x], r[y]));
        } else {
            fluid.push((r[x], r[y], r[txx] - r[tyy]));
        }
    }
    Ok((fluid, walls))
}

/// The colour range of a set of values: the 2nd to 98th percentile (a few disordered particles
/// would otherwise wash out the field).
fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut v: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    let (a, b) = (at(0.02), at(0.98));
    if b > a {
        (a, b)
    } else {
        (a - 1.0, a + 1.0)
    }
}

/// One line on a run's outcome, for a panel title.
fn outcome(run: &CachedRun) -> String {
    let s = &run.summary;
    let swell = match s.swell_ratio.as_ref().map(|w| w.mean) {
        Some(m) if m.is_finite() => format!("mean swell {m:.3}"),
        _ => "no swell measured".into(),
    };
    match &run.unstable {
        Some(_) => format!("unstable at t = {:.2} ms", 1e3 * s.t_end),
        None => format!(
            "t = {:.1} ms, {swell}, {}",
            1e3 * s.t_end,
            if s.die.as_ref().is_some_and(|d| d.steady) {
                "steady"
            } else {
                "not steady"
            }
        ),
    }
}

/// Particle plots of the die exit region, coloured by N1, one panel per run.
fn die_particles(
    ctx: &Ctx,
    name: &str,
    title: &str,
    runs: &[(String, CachedRun)],
) -> Result<(), String> {
    die_particles_in(ctx, name, title, runs, (0.15, 0.27, -0.008, 0.018))
}

/// [`die_particles`] over `window` = (x0, x1, y0, y1) \[m\].
fn die_particles_in(
    ctx: &Ctx,
    name: &str,
    title: &str,
    runs: &[(String, CachedRun)],
    window: (f64, f64, f64, f64),
) -> Result<(), String> {
    let mut plots = vec![];
    // The colour range comes from the runs that did not blow up (when there are any): the
    // stresses of a failing run reach 100 times the steady ones and would wash out the rest.
    let any_stable = runs.iter().any(|(_, r)| r.unstable.is_none());
    let mut all = vec![];
    for (label, run) in runs {
        let (fluid, walls) = particles_n1(run)?;
        if run.unstable.is_none() || !any_stable {
            let (x0, x1, y0, y1) = window;
            all.extend(
                fluid
                    .iter()
                    .filter(|p| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1)
                    .map(|p| p.2),
            );
        }
        plots.push(Scatter {
            title: format!("{label}: {}", outcome(run)),
            points: fluid,
            grey: walls,
            window,
        });
    }
    draw_scatters(
        &ctx.png(name),
        title,
        &plots,
        "N1 = Txx − Tyy [Pa]",
        range_of(all.into_iter()),
        1100,
    )
}

/// The final free surfaces (upper and lower edge) of several runs in one panel.
fn surfaces(runs: &[(String, CachedRun)]) -> Result<Panel, String> {
    let mut p = Panel::new(
        "Free surface of the extrudate (upper and lower edge)",
        "x [m]",
        "y [m]",
    );
    if let Some((_, first)) = runs.first() {
        // The last centimetre of the die walls, for reference.
        let g = scene_of(&first.dir)?.geometry;
        for y in [0.0, g.width] {
            let wall = vec![(g.length - 0.01, y), (g.length, y)];
            p.series.push(Series::new(
                "",
                wall,
                Mark::Line,
                plotters::style::RGBColor(150, 150, 150),
            ));
        }
    }
    for (k, (label, run)) in runs.iter().enumerate() {
        let (top, bottom) = surface_edges(run)?;
        p.series
            .push(Series::new(label.clone(), top, Mark::LineDots, colour(k)));
        p.series
            .push(Series::new("", bottom, Mark::LineDots, colour(k)));
    }
    Ok(p)
}

/// [`surfaces`] with each run's smoothed surface drawn as a line beside its outermost particles
/// (the dots): the benchmark die's measure ([`smoothed_edges`]), which does not follow the rows.
fn surfaces_smoothed(runs: &[(String, CachedRun)]) -> Result<Panel, String> {
    let mut p = surfaces(runs)?;
    for series in p
        .series
        .iter_mut()
        .filter(|s| matches!(s.mark, Mark::LineDots))
    {
        series.mark = Mark::Dots;
    }
    for (k, (label, run)) in runs.iter().enumerate() {
        let (top, bottom) = smoothed_edges(run)?;
        p.series.push(Series::new(
            format!("{label}, smoothed"),
            top,
            Mark::Line,
            colour(k),
        ));
        p.series
            .push(Series::new("", bottom, Mark::Line, colour(k)));
    }
    Ok(p)
}

/// A run's final smoothed free surface, upper and lower edge `(x, y)`: the 1/2 level of the
/// fluid's colour function ([`swellsph::observe::interface_extent`], the measure of the benchmark
/// die's `smoothed` swell) across the lines x = const every dx from the die exit to the end of the
/// outflow, from the run's `particles.csv` with the scene's kernel and h and `V_j = m/ρ_j`,
/// `m = ρ0 dx dy` (the lattice's particle mass); kind codes 0 and 4 (fluid, surface fluid) are
/// the fluid.
fn smoothed_edges(run: &CachedRun) -> Result<(Points, Points), String> {
    use swellsph::kernel::KernelChoice;
    use swellsph::observe::interface_extent;
    use swellsph::particles::Kind;
    let scene = scene_of(&run.dir)?;
    let t = Table::read(&run.dir.join("particles.csv"))?;
    let (cx, cy, ck, cr) = (t.col("x")?, t.col("y")?, t.col("kind")?, t.col("rho")?);
    let (dx, dy) = scene.spacing();
    let h = scene.resolution.h_factor * dx.max(dy);
    let mass = scene.fluid.density * dx * dy;
    let x: Vec<Vector2<f64>> = t.rows.iter().map(|r| Vector2::new(r[cx], r[cy])).collect();
    let volume: Vec<f64> = t.rows.iter().map(|r| mass / r[cr]).collect();
    let kind: Vec<Kind> = t
        .rows
        .iter()
        .map(|r| {
            if r[ck] == 0.0 || r[ck] == 4.0 {
                Kind::Fluid
            } else {
                Kind::Wall
            }
        })
        .collect();
    let exit = scene.length();
    let stations = (scene.outflow_length() / dx).floor() as usize;
    let (mut top, mut bottom) = (vec![], vec![]);
    for k in 0..=stations {
        let x_s = exit + k as f64 * dx;
        let extent = match scene.resolution.kernel {
            KernelChoice::Quintic => interface_extent(QuinticSpline, h, &x, &volume, &kind, x_s),
            KernelChoice::Cubic => interface_extent(CubicSpline, h, &x, &volume, &kind, x_s),
            KernelChoice::WendlandC2 => interface_extent(WendlandC2, h, &x, &volume, &kind, x_s),
        };
        if let Some((lo, hi)) = extent {
            bottom.push((x_s, lo));
            top.push((x_s, hi));
        }
    }
    Ok((top, bottom))
}

/// A run's final free surface, upper and lower edge `(x, y)`, from its `surface.csv` (written at
/// the end of a run, or from the last state at an unstable stop).
fn surface_edges(run: &CachedRun) -> Result<(Points, Points), String> {
    let t = Table::read(&run.dir.join("surface.csv"))?;
    let (cx, ct, cb) = (t.col("x")?, t.col("y_top")?, t.col("y_bottom")?);
    let rows: Vec<[f64; 3]> = t.rows.iter().map(|r| [r[cx], r[ct], r[cb]]).collect();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    Ok((
        rows.iter().map(|r| (r[0], r[1])).filter(finite).collect(),
        rows.iter().map(|r| (r[0], r[2])).filter(finite).collect(),
    ))
}

/// Profiles across the die at the profile station (station.csv) of several runs: vx, Txx,
/// Txy, N1. Runs stopped by the instability guard are left out: their profile is of a failing
/// state, not of the steady flow the figure compares.
fn station_panels(runs: &[(String, CachedRun)]) -> Result<Vec<Panel>, String> {
    let runs: Vec<&(String, CachedRun)> =
        runs.iter().filter(|(_, r)| r.unstable.is_none()).collect();
    let mut panels = vec![];
    let at = match runs.first() {
        Some((_, r)) => format!("x = {} m", short(scene_of(&r.dir)?.profile_station_x())),
        None => "the profile station".into(),
    };
    for (col, name, unit) in [
        ("vx", "Velocity vx", "vx [m/s]"),
        ("txx", "Normal stress Txx", "Txx [Pa]"),
        ("txy", "Shear stress Txy", "Txy [Pa]"),
        ("n1", "First normal-stress difference N1", "N1 [Pa]"),
    ] {
        let mut p = Panel::new(format!("{name} across the die at {at}"), "y [m]", unit);
        for (k, (label, run)) in runs.iter().enumerate() {
            let t = Table::read(&run.dir.join("station.csv"))?;
            p.series.push(Series::new(
                label.clone(),
                t.pairs("y", col, |_| true)?,
                Mark::LineDots,
                colour(k),
            ));
        }
        panels.push(p);
    }
    Ok(panels)
}

fn fig4_6(ctx: &Ctx) -> Result<(), String> {
    let runs = ctx.study("forms")?;
    die_particles(
        ctx,
        "fig4_6_forms",
        "Fig. 4-6: the eight constitutive forms at the die exit (claim C14)",
        &runs,
    )?;
    Ok(())
}

fn fig4_7(ctx: &Ctx) -> Result<(), String> {
    let runs = ctx.study("cases")?;
    die_particles(
        ctx,
        "fig4_7_cases",
        "Fig. 4-7: stress-divergence Cases 1–4 at the die exit (claim C15)",
        &runs,
    )?;
    // The unstable Cases are left out of the profiles (`station_panels`): named in the title.
    let unstable: Vec<&str> = runs
        .iter()
        .filter(|(_, r)| r.unstable.is_some())
        .map(|(l, _)| l.as_str())
        .collect();
    let panels = station_panels(&runs)?;
    let title = if unstable.is_empty() {
        "Fig. 4-8: Cases 1–4, profiles across the die (claim C15)".to_string()
    } else {
        format!(
            "Fig. 4-8: Cases 1–4, profiles across the die (claim C15; unstable, no profile: {})",
            unstable.join(", ")
        )
    };
    draw_panels(
        &ctx.png("fig4_8_cases_profiles"),
        &title,
        &panels,
        2,
        (620, 440),
    )?;
    Ok(())
}

/// A study's particle plot and its free surfaces: `(name, title)` of each PNG.
fn particles_and_surfaces(
    ctx: &Ctx,
    study: &str,
    particles: (&str, &str),
    surface: (&str, &str),
) -> Result<(), String> {
    let runs = ctx.study(study)?;
    die_particles(ctx, particles.0, particles.1, &runs)?;
    let mut p = surfaces_smoothed(&runs)?;
    p.title = "Free surfaces (dots: outermost particles; lines: smoothed, the colour function's 1/2 level)".into();
    draw_panels(&ctx.png(surface.0), surface.1, &[p], 1, (1000, 460))
}

fn fig4_9(ctx: &Ctx) -> Result<(), String> {
    particles_and_surfaces(
        ctx,
        "swell-vs-contraction",
        (
            "fig4_9_contraction",
            "Fig. 4-9: swelling (Ψ1 < 0) against contraction (Ψ1 > 0) (claim C16)",
        ),
        (
            "fig4_10_contraction_surface",
            "Fig. 4-10: free surfaces, Ψ1 < 0 against Ψ1 > 0 (claim C16)",
        ),
    )
}

fn fig4_11(ctx: &Ctx) -> Result<(), String> {
    particles_and_surfaces(
        ctx,
        "velocity-effect",
        (
            "fig4_11_velocity",
            "Fig. 4-11: low against high extrusion velocity (claim C17)",
        ),
        (
            "fig4_12_velocity_surface",
            "Fig. 4-12: free surfaces at low and high velocity (claim C17)",
        ),
    )
}

fn fig4_13(ctx: &Ctx) -> Result<(), String> {
    let mut swell_panels = vec![];
    for (re, study) in [(5, "table4-1-re5"), (10, "table4-1-re10")] {
        let runs = ctx.study(study)?;
        let name = format!("fig4_13_de_sweep_re{re}");
        die_particles(
            ctx,
            &name,
            &format!("Fig. 4-13: De sweep at Re = {re} (Table 4-1), particles at the die exit"),
            &runs,
        )?;
        // Fig. 4-14: steady members only (the steady-state criterion met, not merely stable).
        let steady: Vec<&CachedRun> = runs
            .iter()
            .map(|(_, r)| r)
            .filter(|r| {
                r.unstable.is_none()
                    && r.summary.swell_ratio.is_some()
                    && r.summary.die.as_ref().is_some_and(|d| d.steady)
            })
            .collect();
        let first_unstable = runs.iter().find(|(_, r)| r.unstable.is_some());
        let mut p = Panel::new(
            format!(
                "Re = {re}{}",
                first_unstable.map_or(String::new(), |(_, r)| format!(
                    " (unstable from De = {:.2})",
                    r.summary.deborah
                ))
            ),
            "De [–]",
            "swell ratio [–]",
        );
        let stations = steady
            .first()
            .map(|r| r.summary.swell_ratio.as_ref().unwrap().x.clone())
            .unwrap_or_default();
        for (k, xs) in stations.iter().enumerate() {
            let pts = steady
                .iter()
                .map(|r| {
                    (
                        r.summary.deborah,
                        r.summary.swell_ratio.as_ref().unwrap().ratio[k],
                    )
                })
                .collect();
            p.series.push(Series::new(
                format!("x = {xs:.2} m"),
                pts,
                Mark::LineDots,
                colour(k),
            ));
        }
        let mean = steady
            .iter()
            .map(|r| {
                (
                    r.summary.deborah,
                    r.summary.swell_ratio.as_ref().unwrap().mean,
                )
            })
            .collect();
        p.series
            .push(Series::new("mean", mean, Mark::LineDots, colour(6)));
        swell_panels.push(p);
        // Fig. 4-15: stress profiles at the station, by De.
        let labelled: Vec<(String, CachedRun)> = runs
            .iter()
            .map(|(_, r)| (format!("De = {:.2}", r.summary.deborah), r.clone()))
            .collect();
        let name = format!("fig4_15_stress_profiles_re{re}");
        draw_panels(
            &ctx.png(&name),
            &format!("Fig. 4-15: profiles across the die against De, Re = {re} (stable members)"),
            &station_panels(&labelled)?,
            2,
            (620, 440),
        )?;
    }
    draw_panels(
        &ctx.png("fig4_14_swell_vs_de"),
        "Fig. 4-14: steady swell ratio against De at the three stations and their mean (claims C18, C19)",
        &swell_panels,
        2,
        (620, 460),
    )?;
    Ok(())
}

/// The benchmark die's swell along the extrudate at the last sample of each run: the smoothed
/// ratio (the colour function's 1/2 level) and the outermost particles' ratio at every station,
/// against the distance past the exit in units of H.
fn bench_swell_profiles(runs: &[(String, CachedRun)]) -> Result<Panel, String> {
    let mut p = Panel::new(
        "Swell ratio along the extrudate (last sample)",
        "distance past the exit / H",
        "swell ratio",
    );
    for (k, (label, run)) in runs.iter().enumerate() {
        let scene = scene_of(&run.dir)?;
        let (exit, width) = (scene.length(), scene.geometry.width);
        let t = Table::read(&run.dir.join("swell.csv"))?;
        let ct = t.col("t")?;
        let last = t
            .rows
            .iter()
            .map(|r| r[ct])
            .fold(f64::NEG_INFINITY, f64::max);
        let at_last = |r: &[f64]| r[ct] == last;
        let scaled = |v: Vec<(f64, f64)>| -> Points {
            v.into_iter()
                .map(|(x, s)| ((x - exit) / width, s))
                .filter(|q| q.1.is_finite())
                .collect()
        };
        p.series.push(Series::new(
            format!("{label}, smoothed"),
            scaled(t.pairs("x", "smoothed", at_last)?),
            Mark::LineDots,
            colour(k),
        ));
        p.series.push(Series::new(
            format!("{label}, outermost particles"),
            scaled(t.pairs("x", "ratio", at_last)?),
            Mark::Dots,
            colour(k),
        ));
    }
    Ok(p)
}

fn bench_viscous_term(ctx: &Ctx) -> Result<(), String> {
    let runs = ctx.study("viscous-term")?;
    let mut p = bench_swell_profiles(&runs)?;
    p.title = format!(
        "Swell along the extrudate: {}",
        runs.iter()
            .map(|(l, r)| format!("{l} {}", outcome(r)))
            .collect::<Vec<_>>()
            .join("; ")
    );
    draw_panels(
        &ctx.png("bench_viscous_term_swell"),
        "Benchmark die, ny = 10, Re = 1: the free surface's viscous term (claim C28)",
        &[p],
        1,
        (1000, 460),
    )?;
    die_particles_in(
        ctx,
        "bench_viscous_term_particles",
        "Benchmark die, ny = 10, Re = 1: full-stress viscous term against the Laplacian (claim C28)",
        &runs,
        (0.03, 0.15, -0.004, 0.014),
    )
}

fn fig4_16(ctx: &Ctx) -> Result<(), String> {
    let runs = vec![
        ("WSPH".to_string(), ctx.run("die-swell", &[])?),
        (
            "ISPH".to_string(),
            ctx.run("die-swell", &["solver.kind=isph"])?,
        ),
    ];
    let mut p = surfaces_smoothed(&runs)?;
    p.title = format!(
        "Free surfaces (dots: outermost particles; lines: smoothed): WSPH {}; ISPH {}",
        outcome(&runs[0].1),
        outcome(&runs[1].1)
    );
    let title = format!(
        "Fig. 4-16: WSPH against ISPH, De = {:.3}, Re = {:.2} (claim C22)",
        runs[0].1.summary.deborah, runs[0].1.summary.reynolds
    );
    draw_panels(
        &ctx.png("fig4_16_wsph_isph_surface"),
        &title,
        &[p],
        1,
        (1000, 460),
    )?;
    die_particles(
        ctx,
        "fig4_17_wsph_isph_particles",
        "Fig. 4-17: WSPH against ISPH at the die exit (claim C22)",
        &runs,
    )?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Work against error.

/// One member of the work-precision study: solver, kernel, dx [m], wall time [s], error [–].
struct WorkPoint {
    solver: String,
    kernel: String,
    dx: f64,
    seconds: f64,
    error: f64,
}

/// The column index of a named column of the CSV table at `path` with header line `header`.
fn csv_columns<'a>(
    path: &'a std::path::Path,
    header: Option<&'a str>,
) -> Result<impl Fn(&str) -> Result<usize, String> + 'a, String> {
    let header: Vec<&str> = header
        .ok_or_else(|| format!("{}: empty table", path.display()))?
        .split(',')
        .collect();
    Ok(move |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("no column `{name}` in {}", path.display()))
    })
}

/// A measured work-precision table (`verification/work-precision*.csv`, the `sweep.csv` of
/// `swellsph sweep scenes/studies/work-precision*.toml --threads 1`): labels
/// `<solver>-<kernel>-<nx>x<ny>` over a channel of `length` \[m\].
fn work_points(path: &std::path::Path, length: f64) -> Result<Vec<WorkPoint>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let col = csv_columns(path, lines.next())?;
    let (cl, cs, ce, cw) = (
        col("label")?,
        col("status")?,
        col("profile_error")?,
        col("wall_seconds")?,
    );
    let mut out = vec![];
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.get(cs) != Some(&"ok") {
            continue;
        }
        let label = cells[cl];
        let (rest, res) = label
            .rsplit_once('-')
            .ok_or_else(|| format!("label {label}"))?;
        let (solver, kernel) = rest
            .split_once('-')
            .ok_or_else(|| format!("label {label}"))?;
        let nx: f64 = res
            .split_once('x')
            .and_then(|(a, _)| a.parse().ok())
            .ok_or_else(|| format!("label {label}"))?;
        let num = |c: usize| cells[c].parse::<f64>().map_err(|e| format!("{label}: {e}"));
        out.push(WorkPoint {
            solver: solver.into(),
            kernel: kernel.into(),
            dx: length / nx,
            seconds: num(cw)?,
            error: num(ce)?,
        });
    }
    Ok(out)
}

/// The two panels of one work-precision table: error against wall time and against dx, one
/// line per solver and kernel, the observed order between the two finest spacings in the legend.
fn work_panels(case: &str, points: &[WorkPoint]) -> [Panel; 2] {
    let y = "log10(max |vx − reference| / v_max) [–]";
    let mut time_panel = Panel::new(
        format!("{case}: error against wall time (1 thread)"),
        "log10(wall time) [log10 s]",
        y,
    );
    let mut dx_panel = Panel::new(
        format!("{case}: error against spacing (h = 1.6 max(dx, dy))"),
        "log10(dx) [log10 m]",
        y,
    );
    let mut k = 0;
    for solver in ["wsph", "isph"] {
        for kernel in ["quintic", "cubic", "wendland-c2"] {
            let mut line: Vec<&WorkPoint> = points
                .iter()
                .filter(|p| p.solver == solver && p.kernel == kernel)
                .collect();
            if line.is_empty() {
                continue;
            }
            line.sort_by(|a, b| b.dx.total_cmp(&a.dx));
            let order = match line.as_slice() {
                [.., a, b] => (b.error / a.error).ln() / (b.dx / a.dx).ln(),
                _ => f64::NAN,
            };
            let label = format!("{} {kernel} (order {order:.2})", solver.to_uppercase());
            time_panel.series.push(Series::new(
                label.clone(),
                line.iter()
                    .map(|p| (p.seconds.log10(), p.error.log10()))
                    .collect(),
                Mark::LineDots,
                colour(k),
            ));
            dx_panel.series.push(Series::new(
                label,
                line.iter()
                    .map(|p| (p.dx.log10(), p.error.log10()))
                    .collect(),
                Mark::LineDots,
                colour(k),
            ));
            k += 1;
        }
    }
    [time_panel, dx_panel]
}

fn work_precision(ctx: &Ctx) -> Result<(), String> {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut panels = vec![];
    // The Poiseuille table is required; the second-order channel's is drawn once it is measured.
    let poiseuille = work_points(&root.join("verification/work-precision.csv"), 5e-4)?;
    panels.extend(work_panels("Poiseuille, t = 0.45 s", &poiseuille));
    let second = root.join("verification/work-precision-second-order.csv");
    if second.is_file() {
        let points = work_points(&second, 0.2)?;
        panels.extend(work_panels("Second-order channel, t = 0.01 s", &points));
    }
    draw_panels(
        &ctx.png("work_precision"),
        "Work against error: WSPH and ISPH, three kernels, h = 1.6 max(dx, dy)",
        &panels,
        2,
        (760, 560),
    )
}

/// One row of `verification/benchmark-ladder.csv` (one run).
struct LadderRow {
    solver: String,
    re: f64,
    ny: f64,
    t_end: f64,
    rest: bool,
    final_mean: f64,
    alpha: f64,
    /// WSPH's cfl (NaN for ISPH).
    cfl: f64,
    implicit: bool,
    antuono: bool,
}

/// The rows of the benchmark-die ladder, `verification/benchmark-ladder.csv` (one measured run per row:
/// solver, re, ny, t_end, start, final_mean, final_spread, time_mean, time_std, time_from, steps,
/// wall_seconds, code, density_invariance: ISPH's α, 0 for WSPH; cfl: WSPH's `solver.cfl`, `-`
/// for ISPH; viscous_step: `explicit` or `implicit`; diffusion_form: WSPH's δ-SPH pair term,
/// `molteni-colagrossi` or `antuono`, `-` for ISPH).
fn ladder_rows() -> Result<Vec<LadderRow>, String> {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("verification/benchmark-ladder.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let col = csv_columns(&path, lines.next())?;
    let (cs, cr, cn, ct, cst, cm, ca, ccfl, cvs, cdf) = (
        col("solver")?,
        col("re")?,
        col("ny")?,
        col("t_end")?,
        col("start")?,
        col("final_mean")?,
        col("density_invariance")?,
        col("cfl")?,
        col("viscous_step")?,
        col("diffusion_form")?,
    );
    let mut rows = vec![];
    for (k, line) in lines.enumerate() {
        let c: Vec<&str> = line.split(',').collect();
        let num = |i: usize| {
            c.get(i)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| format!("{} line {}: column {i}", path.display(), k + 2))
        };
        rows.push(LadderRow {
            solver: c[cs].to_string(),
            re: num(cr)?,
            ny: num(cn)?,
            t_end: num(ct)?,
            rest: c.get(cst) == Some(&"rest"),
            final_mean: num(cm)?,
            alpha: num(ca)?,
            cfl: c.get(ccfl).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN),
            implicit: c.get(cvs) == Some(&"implicit"),
            antuono: c.get(cdf) == Some(&"antuono"),
        });
    }
    Ok(rows)
}

/// A ladder: `(ny, final smoothed swell)` of the rows that `keep` selects, by increasing ny
/// (the last row of a level if it has several).
fn ladder_of(rows: &[LadderRow], keep: impl Fn(&LadderRow) -> bool) -> Vec<(f64, f64)> {
    let mut levels: Vec<(f64, f64)> = vec![];
    for r in rows.iter().filter(|r| keep(r)) {
        match levels.iter_mut().find(|l| l.0 == r.ny) {
            Some(l) => l.1 = r.final_mean,
            None => levels.push((r.ny, r.final_mean)),
        }
    }
    levels.sort_by(|a, b| a.0.total_cmp(&b.0));
    levels
}

/// The Richardson extrapolation of a ladder's three finest levels, if they are 2 apart each and
/// converge monotonically.
fn extrapolate(levels: &[(f64, f64)]) -> Option<crate::richardson::Richardson> {
    match levels {
        [.., (n1, s1), (n2, s2), (n3, s3)] if *n2 == 2.0 * n1 && *n3 == 2.0 * n2 => {
            crate::richardson::richardson([*s1, *s2, *s3], 2.0)
        }
        _ => None,
    }
}

/// A legend entry for a ladder: `name`, and its order and extrapolation where it has one.
fn ladder_label(name: &str, levels: &[(f64, f64)]) -> String {
    match (extrapolate(levels), levels) {
        (Some(x), _) => format!(
            "{name}: order {:.2}, {:.3} ± {:.3}",
            x.order, x.extrapolated, x.gci
        ),
        (None, [.., _, _, _]) => format!("{name}: no monotone convergence"),
        _ => name.to_string(),
    }
}

/// A vertical bar from `y − e` to `y + e` at `x` with a dot at `y` (an extrapolation ± GCI).
fn error_bar(x: f64, y: f64, e: f64) -> Points {
    vec![(x, y - e), (x, y), (x, y + e)]
}

/// `panel` with a ladder's swell against 1/ny and, where it has one, its extrapolation ± GCI at
/// 1/ny = 0 in the same colour; nothing for an empty ladder.
fn with_ladder(panel: Panel, name: &str, levels: &[(f64, f64)], c: usize) -> Panel {
    if levels.is_empty() {
        return panel;
    }
    let points: Points = levels.iter().map(|&(n, s)| (1.0 / n, s)).collect();
    let panel = panel.with(Series::new(
        ladder_label(name, levels),
        points,
        Mark::LineDots,
        colour(c),
    ));
    match extrapolate(levels) {
        Some(x) => panel.with(Series::new(
            "",
            error_bar(0.0, x.extrapolated, x.gci),
            Mark::LineDots,
            colour(c),
        )),
        None => panel,
    }
}

/// The benchmark die's ladders: refinement per Re, the pair term and ISPH beside them, and the
/// swell against Re.
fn bench_ladder(ctx: &Ctx) -> Result<(), String> {
    let rows = ladder_rows()?;
    // The scene's ladders (WSPH, Antuono's pair term, cfl 0.375), per Re: Re ≤ 1 from rest to
    // 0.15 s (Re = 0.1 with the implicit viscous step), Re ≥ 5 from the developed profile to 0.3 s.
    let res = [0.1, 1.0, 5.0, 10.0];
    let ladders: Vec<Vec<(f64, f64)>> = res
        .iter()
        .map(|&re| {
            ladder_of(&rows, |r| {
                r.solver == "wsph"
                    && r.antuono
                    && r.re == re
                    && r.cfl == 0.375
                    && r.implicit == (re < 1.0)
                    && r.rest == (re <= 1.0)
            })
        })
        .collect();
    let reference = |x0: f64, x1: f64| {
        Series::new(
            "planar creeping flow, 1.19",
            vec![(x0, 1.19), (x1, 1.19)],
            Mark::Line,
            colour(3),
        )
    };
    let mut refine = Panel::new(
        "WSPH, the scene (Antuono δ-SPH): swell against 1/ny",
        "1/ny [–]",
        "final smoothed swell [–]",
    );
    let mut limits: Vec<(f64, crate::richardson::Richardson)> = vec![];
    for (k, (&re, levels)) in res.iter().zip(&ladders).enumerate() {
        refine = with_ladder(refine, &format!("Re = {re}"), levels, [5, 0, 2, 1][k]);
        if let Some(x) = extrapolate(levels) {
            limits.push((re, x));
        }
    }
    if refine.series.is_empty() {
        return Err("verification/benchmark-ladder.csv: no WSPH Antuono row".into());
    }
    refine = refine.with(reference(0.0, 0.1));
    // The same refinement with the Molteni–Colagrossi pair term (the runs before the scene took
    // Antuono's) and with ISPH, at Re = 1 and 0.1.
    let mc_re1 = ladder_of(&rows, |r| {
        r.solver == "wsph" && !r.antuono && r.re == 1.0 && r.rest && r.cfl == 0.125 && !r.implicit
    });
    let mc_re01 = ladder_of(&rows, |r| {
        r.solver == "wsph" && !r.antuono && r.re == 0.1 && r.rest && r.implicit
    });
    let isph = ladder_of(&rows, |r| {
        r.solver == "isph" && r.re == 1.0 && !r.rest && r.alpha == 0.1 && r.t_end <= 0.151
    });
    let mut compare = Panel::new(
        "Re = 1 and 0.1: δ-SPH's pair term and ISPH",
        "1/ny [–]",
        "final smoothed swell [–]",
    );
    for (k, (name, levels)) in [
        ("WSPH, Antuono, Re = 1", ladders[1].clone()),
        ("WSPH, Antuono, Re = 0.1", ladders[0].clone()),
        ("WSPH, Molteni–Colagrossi, Re = 1 (cfl 0.125)", mc_re1),
        ("WSPH, Molteni–Colagrossi, Re = 0.1", mc_re01),
        ("ISPH, α = 0.1, developed start, Re = 1", isph),
    ]
    .into_iter()
    .enumerate()
    {
        compare = with_ladder(compare, name, &levels, [0, 5, 6, 7, 4][k]);
    }
    compare = compare.with(reference(0.0, 0.1));
    // Swell against Re: the scene's final swell per level, the extrapolations with their index,
    // and ISPH (α = 0.1, developed start; from rest at Re = 0.1 it breaks up).
    let mut by_re = Panel::new("Swell against Re", "Re [–]", "final smoothed swell [–]");
    for (k, ny) in [10.0, 20.0, 40.0].into_iter().enumerate() {
        let points: Points = res
            .iter()
            .zip(&ladders)
            .filter_map(|(&re, levels)| levels.iter().find(|l| l.0 == ny).map(|l| (re, l.1)))
            .collect();
        if points.len() > 1 {
            by_re = by_re.with(Series::new(
                format!("WSPH, ny = {ny}"),
                points,
                Mark::LineDots,
                colour([5, 0, 6][k]),
            ));
        }
    }
    for (k, (re, x)) in limits.iter().enumerate() {
        by_re = by_re.with(Series::new(
            if k == 0 {
                "WSPH, Richardson-extrapolated ± GCI"
            } else {
                ""
            },
            error_bar(*re, x.extrapolated, x.gci),
            Mark::LineDots,
            colour(1),
        ));
    }
    for (k, ny) in [10.0, 20.0].into_iter().enumerate() {
        let points: Points = res
            .iter()
            .filter_map(|&re| {
                rows.iter()
                    .filter(|r| {
                        r.solver == "isph"
                            && r.ny == ny
                            && r.re == re
                            && r.alpha == 0.1
                            && !r.rest
                            && r.t_end >= if re >= 5.0 { 0.299 } else { 0.149 }
                    })
                    .last()
                    .map(|r| (re, r.final_mean))
            })
            .collect();
        if points.len() > 1 {
            by_re = by_re.with(Series::new(
                format!("ISPH, α = 0.1, ny = {ny}"),
                points,
                Mark::LineDots,
                colour([2, 4][k]),
            ));
        }
    }
    by_re = by_re.with(reference(0.0, 10.0));
    draw_panels(
        &ctx.png("bench_ladder"),
        "Benchmark die, Newtonian: refinement and Reynolds number (runs of verification/benchmark-ladder.csv)",
        &[refine, compare, by_re],
        3,
        (560, 470),
    )
}

fn stability_map(ctx: &Ctx) -> Result<(), String> {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("verification/stability-map.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: {e} (measure it: cargo test --release --test stability_map -- --ignored)",
            path.display()
        )
    })?;
    // Columns: solver,treatment,re,velocity,de_steady,de_failed,psi1_steady,psi1_failed,runs,
    // status_failed,code,failure (the quoted failure text last may hold commas: only the first
    // nine fields are read).
    let mut curves: Vec<(String, Points, Points)> = vec![];
    for (k, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.splitn(10, ',').collect();
        if f.len() < 10 {
            return Err(format!("{} line {}: too few fields", path.display(), k + 1));
        }
        let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
        let (re, de, psi) = (num(f[2]), num(f[4]), num(f[6]).abs());
        // A curve counts once bracketed: a steady and a failing De (a row whose every run was
        // steady holds only a lower bound).
        if !(re.is_finite() && de.is_finite() && num(f[5]).is_finite()) {
            continue;
        }
        let label = format!("{} {}", f[0].to_uppercase(), f[1]);
        match curves.iter_mut().find(|c| c.0 == label) {
            Some(c) => {
                c.1.push((re, de));
                c.2.push((re, psi * 1e3));
            }
            None => curves.push((label, vec![(re, de)], vec![(re, psi * 1e3)])),
        }
    }
    if curves.is_empty() {
        return Err(format!("{}: no measured curve yet", path.display()));
    }
    let mut de_panel = Panel::new(
        "Largest De reaching steady swell (default die, 100 × 13)",
        "Re [–]",
        "De [–]",
    );
    let mut psi_panel = Panel::new("The same bound as |Ψ1|", "Re [–]", "|Ψ1| [1e-3 Pa s²]");
    for (k, (label, de, psi)) in curves.into_iter().enumerate() {
        let (mut de, mut psi) = (de, psi);
        de.sort_by(|a, b| a.0.total_cmp(&b.0));
        psi.sort_by(|a, b| a.0.total_cmp(&b.0));
        de_panel = de_panel.with(Series::new(label.clone(), de, Mark::LineDots, colour(k)));
        psi_panel = psi_panel.with(Series::new(label, psi, Mark::LineDots, colour(k)));
    }
    // The thesis's WSPH upper bounds (§4.4.5): De = 0.3 at Re = 5 and 0.5 at Re = 10, i.e.
    // |Ψ1| = De μH/v = 6e-3 and 5e-3 Pa s² (μ = 10 Pa s, H = 0.01 m, v = Re m/s).
    let thesis = [(5.0, 0.3), (10.0, 0.5)];
    let k = de_panel.series.len();
    de_panel = de_panel.with(Series::new(
        "thesis WSPH (§4.4.5)",
        thesis.to_vec(),
        Mark::Dots,
        colour(k),
    ));
    psi_panel = psi_panel.with(Series::new(
        "thesis WSPH (§4.4.5)",
        thesis
            .iter()
            .map(|&(re, de)| (re, de * 10.0 * 0.01 / re * 1e3))
            .collect(),
        Mark::Dots,
        colour(k),
    ));
    draw_panels(
        &ctx.png("stability_map"),
        "Stability map: WSPH and ISPH, DA/Dt lagged and semi-implicit (claims C20, C20b, C21)",
        &[de_panel, psi_panel],
        2,
        (620, 460),
    )
}
