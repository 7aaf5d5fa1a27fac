//! `swellsph`: command-line entry point.
//!
//! `swellsph run [SCENE]` runs a scene; `check` validates it and prints the derived numbers;
//! `show` prints the resolved scene; `scenes` lists the built-ins; `report` prints the foundation
//! report (kernels, operators, neighbour search, claims status); `sweep` runs a sweep file's
//! members in parallel; `ladder` runs the benchmark die at a resolution ladder and prints its
//! extrapolated swell with an error bar; `bench` times a scene's step loop. Without a command it runs the default die-swell scene (as `swellsph run`).
//!
//! Exit codes: 0 success; 2 bad input (scene, `--set`, arguments); 3 the run went unstable
//! (its summary and earlier outputs are kept); 1 an output could not be written.

#[path = "bin/figures/richardson.rs"]
mod richardson;

use clap::{Parser, Subcommand};
use nalgebra::{Matrix2, Vector2};
use std::process::ExitCode;
use std::time::Instant;
use swellsph::kernel::{grid_integral_2d, CubicSpline, Kernel, QuinticSpline, WendlandC2};
use swellsph::lattice::{interior_probe, rectangular};
use swellsph::neighbours::{CellList, Domain, NeighbourList};
use swellsph::operators::{gradient_at, laplacian_at, second_derivative_at};
use swellsph::register::{render_markdown, Register};
use swellsph::run::{RunError, RunOptions};
use swellsph::scene::Scene;

#[derive(Parser)]
#[command(
    name = "swellsph",
    version,
    about = "2D SPH for extrudate swell of second-order viscoelastic fluids"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// Built-in scene run when SCENE is not given.
const DEFAULT_SCENE: &str = "die-swell";

/// Default wall-clock interval between checkpoints \[s\].
const DEFAULT_CHECKPOINT_SECONDS: f64 = 300.0;

#[derive(clap::Args)]
struct SceneArgs {
    /// Scene file (TOML) or built-in name (`swellsph scenes` lists them).
    #[arg(default_value = DEFAULT_SCENE)]
    scene: String,
    /// Override a scene key, e.g. `--set fluid.viscosity=5` or `--set output.times=[0.1,0.2]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

/// The scene of `swellsph ladder` (the benchmark die by default).
#[derive(clap::Args)]
struct LadderSceneArgs {
    /// Scene file (TOML) or built-in name: a benchmark die (`geometry.kind = "die-swell-benchmark"`).
    #[arg(default_value = "die-swell-benchmark")]
    scene: String,
    /// Override a scene key, e.g. `--set fluid.viscosity=100` (not `resolution.ny`: the levels set it).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its outputs.
    Run {
        #[command(flatten)]
        scene: SceneArgs,
        /// Output directory (default `out/<scene name>/`).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// Wall-clock seconds between checkpoints (`checkpoint.json` in the output directory,
        /// removed when the run ends normally); 0: none.
        #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_CHECKPOINT_SECONDS, allow_negative_numbers = true)]
        checkpoint_every: f64,
        /// Continue the run whose checkpoint is in DIR, into DIR, to the same outputs as an
        /// uninterrupted run. The scene is the checkpoint's (no SCENE, `--set` or `--out`).
        #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "sets", "out"])]
        resume: Option<std::path::PathBuf>,
    },
    /// Validate a scene and print its derived numbers without running.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
    },
    /// Print the fully resolved scene as TOML.
    Show {
        #[command(flatten)]
        scene: SceneArgs,
    },
    /// Run a sweep file: its members in parallel, one summary table (`sweep.csv`, `sweep.md`).
    Sweep {
        /// Sweep file (TOML; see `scenes/studies/`).
        file: std::path::PathBuf,
        /// Output directory (default `out/<sweep name>/`).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Worker threads shared by all members (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Benchmark a scene: its time loop for a fixed number of steps; prints the cost per
    /// particle-step, pair interactions per second and the time share of each pass, and writes
    /// `bench.json`.
    Bench {
        #[command(flatten)]
        scene: SceneArgs,
        /// Steps to run (1 ..= 10 000 000).
        #[arg(long, default_value_t = 200)]
        steps: usize,
        /// Output directory (default `out/bench/<scene name>/`).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run the benchmark die at a resolution ladder (`resolution.ny` at each level, coarse to
    /// fine, a constant refinement ratio) and print its final smoothed swell per level with the
    /// observed order, the Richardson-extrapolated swell and its grid-convergence index. Each
    /// level runs into `<out>/ny<N>/` with checkpoints; a level already finished there (or
    /// checkpointed) with the same resolved scene is reused (or resumed).
    Ladder {
        #[command(flatten)]
        scene: LadderSceneArgs,
        /// The levels' `resolution.ny`, coarse to fine (at least 2; three or more for an order).
        #[arg(long, value_delimiter = ',', default_value = "10,20,40")]
        levels: Vec<usize>,
        /// Output directory (default `out/<scene name>-ladder/`).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// List the built-in scenes.
    Scenes,
    /// Foundation report: kernels, operator accuracy, neighbour search, claims status.
    Report,
    /// Print the claims register (Markdown) embedded in this binary.
    Register,
}

fn kernel_row<K: Kernel>(k: K) {
    // ∫W dA by a midpoint grid sum at spacing h/100 (h = 1).
    let total = grid_integral_2d(k, 1.0, 100);
    println!(
        "  {:<12} support {:.0}h   W(0)·h² = {:.6}   ∫W dA − 1 = {:+.2e}",
        K::NAME,
        k.support(),
        k.w(0.0, 1.0),
        total - 1.0
    );
}

fn operator_row(name: &str, dx: f64, dy: f64) {
    let h = 1.6 * dx.max(dy);
    let (block, i) = interior_probe(
        QuinticSpline,
        dx,
        dy,
        h,
        Vector2::new(0.37 * dx, -0.21 * dy),
    );
    let ctx = block.ctx();
    let lin = block.sample(|x| 2.0 * x.x - 5.0 * x.y);
    let g = gradient_at(&ctx, i, &lin);
    let grad_err = (g - Vector2::new(2.0, -5.0)).norm() / 29f64.sqrt();
    let quad = block.sample(|x| x.x * x.x + x.x * x.y + x.y * x.y);
    let lap_err = (laplacian_at(&ctx, i, &quad) - 4.0).abs() / 4.0;
    let hess = second_derivative_at(&ctx, i, &quad);
    let hess_err = (hess - Matrix2::new(2.0, 1.0, 1.0, 2.0)).abs().max() / 2.0;
    println!(
        "  {name:<22} dx = {dx:.3e}, dy = {dy:.3e}, h = {h:.3e}: {:>3} neighbours; errors: gradient {grad_err:.1e}, Laplacian {lap_err:.1e}, Hessian {hess_err:.1e}",
        ctx.neighbours.of(i).len()
    );
}

fn report() {
    println!(
        "swellsph {} — 2D SPH for extrudate swell of a second-order fluid",
        env!("CARGO_PKG_VERSION")
    );
    println!();
    println!("Kernels (2D):");
    kernel_row(QuinticSpline);
    kernel_row(CubicSpline);
    kernel_row(WendlandC2);
    println!(
        "\nOperators at an interior particle, quintic, h = 1.6·max(dx, dy), field x² + xy + y²:"
    );
    operator_row("square lattice", 1.0, 1.0);
    operator_row("die 200 × 25", 1e-3, 4e-4);
    operator_row("channel 300 × 33", 0.2 / 300.0, 0.01 / 33.0);
    operator_row("Poiseuille 30 × 70", 5e-4 / 30.0, 1e-3 / 70.0);

    let (dx, dy) = (1e-3, 4e-4);
    let x = rectangular(0..=199, 0..=24, dx, dy, Vector2::new(0.5 * dx, 0.5 * dy));
    let radius = QuinticSpline.support() * 1.6 * dx;
    let mut cells = CellList::new();
    let mut nl = NeighbourList::new();
    let t0 = Instant::now();
    let searched = cells.search(&x, radius, &Domain::periodic_x(0.0, 0.2), &mut nl);
    let secs = t0.elapsed().as_secs_f64();
    match searched {
        Ok(()) => println!(
            "\nNeighbour search: {} particles of the die array (periodic in x), {} pairs, {:.2} ms on {} thread(s)",
            x.len(),
            nl.pair_count(),
            secs * 1e3,
            rayon::current_num_threads()
        ),
        Err(e) => println!("\nNeighbour search failed: {e}"),
    }

    let reg = Register::embedded();
    let [rep, refu, notr, pend] = reg.counts();
    println!(
        "\nClaims register: {} claims — {rep} reproduced, {refu} refuted, {notr} not reproduced, {pend} pending",
        reg.claim.len()
    );
    for c in reg
        .claim
        .iter()
        .filter(|c| c.status != swellsph::register::Status::Pending)
    {
        println!("  {:<4} {:<48} {}", c.id, c.title, c.status);
    }
    println!("Full register: verification/CLAIMS.md (or `swellsph register`); run the checks with `cargo test --release`.");
}

fn load(args: &SceneArgs) -> Result<Scene, ExitCode> {
    Scene::load(&args.scene, &args.sets).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

fn check(scene: &Scene) {
    let d = scene.derived();
    println!("scene `{}`: {}", scene.name, scene.description);
    println!(
        "  particles: {} fluid, {} inflow buffer, {} wall, {} dummy ({} boundary layers per wall)",
        d.n_fluid, d.n_inflow, d.n_wall, d.n_dummy, d.wall_layers
    );
    println!("  spacing dx = {:.4e} m, dy = {:.4e} m; h = {:.4e} m ({} × max spacing), support radius {:.4e} m", d.dx, d.dy, d.h, scene.resolution.h_factor, d.support_radius);
    println!(
        "  reference velocity {:.4e} m/s; sound speed {:.4e} m/s",
        d.v_ref, d.sound_speed
    );
    let implicit = scene.solver.viscous_step == swellsph::methods::ViscousStep::Implicit;
    println!(
        "  dt = {:.4e} s, set by the {} bound (CFL {:.4e}, viscous {:.4e}{}, body-force {:.4e} s)",
        d.dt,
        d.dt_bound,
        d.dt_cfl,
        d.dt_viscous,
        if implicit {
            " not applied: implicit viscous step"
        } else {
            ""
        },
        d.dt_force
    );
    if scene.is_benchmark() {
        println!(
            "  Re = {:.4} (ρ U H/η, U = forcing.mean_velocity), De = {:.4} (|Ψ1| v/(μ H), v = 1.5 U)",
            d.reynolds, d.deborah
        );
    } else {
        println!(
            "  Re = {:.4} (ρ v H/μ), De = {:.4} (|Ψ1| v/(μ H))",
            d.reynolds, d.deborah
        );
    }
    if scene.time.t_end > 0.0 {
        println!("  t_end = {} s: about {} steps", scene.time.t_end, d.steps);
    } else {
        println!(
            "  until steady (mean swell change < {} over {} s windows), at most t_max = {} s ({} steps)",
            scene.observers.steady_tolerance, scene.observers.steady_window, scene.time.t_max, d.steps
        );
    }
    println!(
        "  stress divergence: Case {}; wall velocities: {}; elastic gradient traceless: {}",
        scene.solver.stress_divergence,
        format!("{:?}", scene.solver.wall_velocity).to_lowercase(),
        scene.solver.deviatoric_gradient
    );
    match scene.solver.kind {
        swellsph::scene::SolverKind::Wsph => println!(
            "  solver: WSPH (equation of state p = p0 + c²(ρ − ρ0), dt from cfl = {})",
            scene.solver.cfl
        ),
        swellsph::scene::SolverKind::Isph => {
            let ppe = &scene.solver.ppe;
            println!(
                "  solver: ISPH (projection, dt from isph_cfl = {}); PPE by {} (tolerance {:e}, at most {} iterations, volume tolerance {:e}); density invariance α = {}{}; right-hand side's divergence: {}; divergence removed over {}",
                scene.solver.isph_cfl,
                match ppe.method {
                    swellsph::scene::PpeMethod::Bicgstab => format!(
                        "bicgstab with the {} preconditioner",
                        ppe.preconditioner.name()
                    ),
                    swellsph::scene::PpeMethod::Lu => "lu".to_string(),
                },
                ppe.tolerance,
                ppe.max_iterations,
                ppe.volume_tolerance,
                ppe.density_invariance,
                if ppe.density_invariance > 0.0 { "" } else { " (off)" },
                match ppe.divergence {
                    swellsph::scene::ProjectionDivergence::Difference => "difference (3.17)",
                    swellsph::scene::ProjectionDivergence::QuadraticFit =>
                        "quadratic fit next to the free surface",
                },
                match ppe.divergence_time {
                    swellsph::scene::DivergenceTime::Step => "the step".to_string(),
                    swellsph::scene::DivergenceTime::SceneStep =>
                        format!("the scene's step {:.4e} s", scene.derived().dt_bounds),
                }
            )
        }
    }
}

/// The checkpoint interval of `--checkpoint-every` (0: none).
fn checkpoint_interval(seconds: f64) -> Result<Option<std::time::Duration>, ExitCode> {
    if !(seconds.is_finite() && seconds >= 0.0) {
        eprintln!("error: `--checkpoint-every` = {seconds}: must be a finite number of seconds ≥ 0 (0: no checkpoints)");
        return Err(ExitCode::from(2));
    }
    Ok((seconds > 0.0).then(|| std::time::Duration::from_secs_f64(seconds)))
}

/// What `swellsph run` starts from.
enum Start<'a> {
    /// A scene from rest, into `--out` (default `out/<scene name>/`).
    Scene(&'a Scene, Option<std::path::PathBuf>),
    /// The checkpoint in this directory.
    Resume(std::path::PathBuf),
}

/// `swellsph run`.
fn run_command(
    start: Start,
    threads: Option<usize>,
    checkpoint_every: Option<std::time::Duration>,
) -> ExitCode {
    let out_dir = match &start {
        Start::Scene(scene, out) => out
            .clone()
            .unwrap_or_else(|| std::path::PathBuf::from("out").join(&scene.name)),
        Start::Resume(dir) => dir.clone(),
    };
    let pool = match thread_pool(threads) {
        Ok(p) => p,
        Err(c) => return c,
    };
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        progress: true,
        checkpoint_every,
        label: None,
    };
    let result = pool.install(|| match start {
        Start::Scene(scene, _) => swellsph::run::run(scene, &opts),
        Start::Resume(_) => swellsph::run::resume(&opts).map(|(scene, s)| {
            eprintln!(
                "resumed `{}` from its checkpoint in {}",
                scene.name,
                out_dir.display()
            );
            s
        }),
    });
    match result {
        Ok(s) => {
            println!(
                "{}: {} steps to t = {:.4e} s in {:.1} s on {} thread(s); outputs in {}",
                s.scene,
                s.steps,
                s.t_end,
                s.wall_seconds,
                s.threads,
                out_dir.display()
            );
            if let (Some(sw), Some(die)) = (&s.swell_ratio, &s.die) {
                for (x, r) in sw.x.iter().zip(&sw.ratio) {
                    println!("  swell ratio at x = {x:.3} m: {r:.4}");
                }
                println!(
                    "  mean swell ratio {:.4}; centreline velocity {:.4} m/s at the profile station; body force {:.1} N/kg",
                    sw.mean, s.centerline_velocity, die.body_force
                );
                if let Some(f) = &sw.final_swell {
                    println!(
                        "  final smoothed swell {:.4} (spread {:.4} over {} stations); volume swell {}",
                        f.mean,
                        f.spread,
                        f.stations,
                        sw.volume.map_or("not measured".into(), |v| format!("{v:.4}"))
                    );
                }
                println!(
                    "  steady: {}{}; mass flux inlet {:.4}, exit {:.4} kg/(m s)",
                    die.steady,
                    die.steady_at
                        .map(|t| format!(" (at t = {t:.4e} s)"))
                        .unwrap_or_default(),
                    die.mass_flux_inlet,
                    die.mass_flux_exit
                );
            }
            if s.status != "ok" {
                eprintln!(
                    "warning: status {}: {}",
                    s.status,
                    s.message.as_deref().unwrap_or("")
                );
            }
            ExitCode::SUCCESS
        }
        Err(RunError::Unstable(msg, _)) => {
            eprintln!("error: run unstable: {msg}\n  (summary.json and the outputs written so far are in {})", out_dir.display());
            ExitCode::from(3)
        }
        Err(e @ RunError::Resume(_)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn bench_command(
    scene: &Scene,
    steps: usize,
    out: Option<std::path::PathBuf>,
    threads: Option<usize>,
) -> ExitCode {
    use swellsph::bench::BenchError;
    let out_dir = out.unwrap_or_else(|| {
        std::path::PathBuf::from("out")
            .join("bench")
            .join(&scene.name)
    });
    // Checked before the pool starts and before anything is written.
    if let Err(e) = swellsph::bench::bench_scene(scene, steps) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let pool = match thread_pool(threads) {
        Ok(p) => p,
        Err(c) => return c,
    };
    match pool.install(|| swellsph::bench::bench(scene, steps, &out_dir)) {
        Ok(r) => {
            print!("{}", r.render());
            let path = out_dir.join("bench.json");
            let text = serde_json::to_string_pretty(&r).expect("a report serialises");
            if let Err(e) = std::fs::write(&path, text + "\n") {
                eprintln!("error: cannot write {}: {e}", path.display());
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(BenchError::Run(RunError::Unstable(msg, _))) => {
            eprintln!(
                "error: run unstable: {msg}\n  (outputs in {})",
                out_dir.display()
            );
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, ExitCode> {
    if threads == Some(0) {
        eprintln!("error: `--threads` = 0: must be at least 1");
        return Err(ExitCode::from(2));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| {
            eprintln!("error: cannot start the thread pool: {e}");
            ExitCode::from(1)
        })
}

fn sweep_command(
    file: &std::path::Path,
    out: Option<std::path::PathBuf>,
    threads: Option<usize>,
) -> ExitCode {
    let sweep = match swellsph::sweep::Sweep::load(file) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let pool = match thread_pool(threads) {
        Ok(p) => p,
        Err(c) => return c,
    };
    let out_dir = out.unwrap_or_else(|| std::path::PathBuf::from("out").join(&sweep.file.name));
    eprintln!(
        "sweep `{}`: {} members on {} thread(s) into {}",
        sweep.file.name,
        sweep.scenes.len(),
        pool.current_num_threads(),
        out_dir.display()
    );
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = sweep.scenes.len();
    let report = |r: &swellsph::sweep::MemberResult| {
        let k = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        let what = match (&r.summary, &r.error) {
            (Some(s), None) => format!(
                "{}: t = {:.4e} s, mean swell {}",
                s.status,
                s.t_end,
                s.swell_ratio
                    .as_ref()
                    .map(|w| format!("{:.4}", w.mean))
                    .unwrap_or_else(|| "–".into())
            ),
            (_, Some(e)) => format!("failed: {e}"),
            (None, None) => "no result".into(),
        };
        eprintln!("  [{k}/{total}] {}: {what}", r.label);
    };
    match pool.install(|| sweep.run(&out_dir, true, report)) {
        Ok(results) => {
            print!("{}", swellsph::sweep::table_markdown(&sweep.file, &results));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!(
                "error: cannot write the sweep table in {}: {e}",
                out_dir.display()
            );
            ExitCode::from(1)
        }
    }
}

/// A closed pipe (`swellsph check … | head`) ends the program quietly, as for other command-line
/// tools, instead of a panic in `println!`: the default action of SIGPIPE, which the Rust runtime
/// sets to "ignore".
#[cfg(unix)]
fn default_sigpipe() {
    extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
    }
    const SIGPIPE: i32 = 13;
    const SIG_DFL: usize = 0;
    // SAFETY: `signal` from the C library, with a valid signal number and the default action.
    unsafe {
        signal(SIGPIPE, SIG_DFL);
    }
}

fn main() -> ExitCode {
    #[cfg(unix)]
    default_sigpipe();
    let cli = Cli::parse();
    // Without a command: the main job, the default die-swell scene.
    let command = cli.command.unwrap_or(Command::Run {
        scene: SceneArgs {
            scene: DEFAULT_SCENE.into(),
            sets: vec![],
        },
        out: None,
        threads: None,
        checkpoint_every: DEFAULT_CHECKPOINT_SECONDS,
        resume: None,
    });
    match command {
        Command::Report => report(),
        Command::Register => print!("{}", render_markdown(&Register::embedded())),
        Command::Sweep { file, out, threads } => return sweep_command(&file, out, threads),
        Command::Ladder {
            scene,
            levels,
            out,
            threads,
        } => {
            let args = SceneArgs {
                scene: scene.scene,
                sets: scene.sets,
            };
            return match ladder::prepare(&args, &levels) {
                Ok(plan) => ladder::run(plan, out, threads),
                Err(c) => c,
            };
        }
        Command::Scenes => {
            for (name, text) in swellsph::scene::BUILT_IN {
                let desc = Scene::parse(text, name)
                    .map(|s| s.description)
                    .unwrap_or_default();
                println!("{name:<30} {desc}");
            }
        }
        Command::Show { scene } => match load(&scene) {
            Ok(s) => print!("{}", s.to_toml()),
            Err(c) => return c,
        },
        Command::Check { scene } => match load(&scene) {
            Ok(s) => check(&s),
            Err(c) => return c,
        },
        Command::Bench {
            scene,
            steps,
            out,
            threads,
        } => match load(&scene) {
            Ok(s) => return bench_command(&s, steps, out, threads),
            Err(c) => return c,
        },
        Command::Run {
            scene,
            out,
            threads,
            checkpoint_every,
            resume,
        } => {
            let every = match checkpoint_interval(checkpoint_every) {
                Ok(e) => e,
                Err(c) => return c,
            };
            if let Some(dir) = resume {
                return run_command(Start::Resume(dir), threads, every);
            }
            match load(&scene) {
                Ok(s) => return run_command(Start::Scene(&s, out), threads, every),
                Err(c) => return c,
            }
        }
    }
    ExitCode::SUCCESS
}

/// `swellsph ladder`: the benchmark die at a resolution ladder, its extrapolated swell with an
/// error bar.
mod ladder {
    use super::{load, thread_pool, SceneArgs, DEFAULT_CHECKPOINT_SECONDS};
    use std::path::{Path, PathBuf};
    use std::process::ExitCode;
    use swellsph::run::{RunError, RunOptions, Summary};
    use swellsph::scene::Scene;

    /// The validated ladder: one resolved scene per level, coarse to fine, and the refinement
    /// ratio.
    pub struct Plan {
        name: String,
        levels: Vec<(usize, Scene)>,
        ratio: f64,
    }

    /// Checks the levels and resolves each level's scene; nothing is written. Bad input: exit 2
    /// naming what is wrong.
    pub fn prepare(args: &SceneArgs, levels: &[usize]) -> Result<Plan, ExitCode> {
        let bad = |what: String| {
            eprintln!("error: {what}");
            ExitCode::from(2)
        };
        if args
            .sets
            .iter()
            .any(|s| s.trim_start().starts_with("resolution.ny"))
        {
            return Err(bad(
                "`--set resolution.ny`: the ladder sets resolution.ny from `--levels`".into(),
            ));
        }
        if levels.len() < 2 {
            return Err(bad(format!(
                "`--levels` = {levels:?}: at least two levels (three or more for an observed order)"
            )));
        }
        let ratio = levels[1] as f64 / levels[0] as f64;
        let constant = levels
            .windows(2)
            .all(|w| w[1] > w[0] && (w[1] as f64 / w[0] as f64 - ratio).abs() < 1e-12);
        if !constant {
            return Err(bad(format!(
                "`--levels` = {levels:?}: must increase by one constant ratio (e.g. 10,20,40)"
            )));
        }
        let base = load(args)?;
        if !base.is_benchmark() {
            return Err(bad(format!(
                "scene `{}`: `ladder` needs the benchmark die (geometry.kind = \"die-swell-benchmark\"), whose summary has swell_ratio.final",
                base.name
            )));
        }
        let mut plan = Plan {
            name: base.name.clone(),
            levels: vec![],
            ratio,
        };
        for &ny in levels {
            let mut sets = args.sets.clone();
            sets.push(format!("resolution.ny={ny}"));
            let scene = load(&SceneArgs {
                scene: args.scene.clone(),
                sets,
            })?;
            plan.levels.push((ny, scene));
        }
        Ok(plan)
    }

    /// One level's outcome.
    struct Level {
        ny: usize,
        summary: Summary,
        reused: bool,
    }

    /// Runs (or reuses, or resumes) each level in turn and prints the table and the
    /// extrapolation. Exit 3 when a level goes unstable (the later ones are not run), 1 when an
    /// output cannot be written or a level ends without a final swell.
    pub fn run(plan: Plan, out: Option<PathBuf>, threads: Option<usize>) -> ExitCode {
        let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}-ladder", plan.name)));
        let pool = match thread_pool(threads) {
            Ok(p) => p,
            Err(c) => return c,
        };
        let mut done = vec![];
        for (ny, scene) in &plan.levels {
            let dir = out.join(format!("ny{ny}"));
            eprintln!(
                "ladder `{}`: level ny = {ny} in {}",
                plan.name,
                dir.display()
            );
            match pool.install(|| level(scene, &dir)) {
                Ok((summary, reused)) => done.push(Level {
                    ny: *ny,
                    summary,
                    reused,
                }),
                Err(code) => return code,
            }
        }
        print!("{}", table(&plan, &done));
        if done.iter().any(|l| final_swell(&l.summary).is_none()) {
            eprintln!("error: a level ended without a final swell (the plateau's last steady window was not measured before t_end)");
            return ExitCode::from(1);
        }
        ExitCode::SUCCESS
    }

    /// Runs one level into `dir`: reused when `dir` holds a finished run of the same resolved
    /// scene (`scene.toml` and its `summary.json`; one that went unstable is reported as such,
    /// exit 3, since the run is deterministic), resumed when it holds that scene's checkpoint,
    /// run from the start otherwise (a folder of another scene is refused: exit 2).
    fn level(scene: &Scene, dir: &Path) -> Result<(Summary, bool), ExitCode> {
        let text = scene.to_toml();
        let scene_file = dir.join("scene.toml");
        let fail = |code: u8, what: String| {
            eprintln!("error: {what}");
            ExitCode::from(code)
        };
        let existing = std::fs::read_to_string(&scene_file).ok();
        if existing.as_ref().is_some_and(|t| *t != text) {
            return Err(fail(
                2,
                format!(
                    "{} holds a run of another scene: remove it or choose another `--out`",
                    dir.display()
                ),
            ));
        }
        // summary.json is written when a run ends (finished, not steady by t_max, or unstable).
        let before = existing
            .and(std::fs::read_to_string(dir.join("summary.json")).ok())
            .and_then(|t| serde_json::from_str::<Summary>(&t).ok());
        match before {
            Some(s) if s.status == "unstable" => {
                return Err(fail(
                    3,
                    format!(
                        "level ny = {} went unstable before (the same scene, deterministic): {}\n  (its outputs are in {})",
                        scene.resolution.ny,
                        s.message.as_deref().unwrap_or(""),
                        dir.display()
                    ),
                ))
            }
            Some(s) => {
                eprintln!("  finished before: reused");
                return Ok((s, true));
            }
            None => {}
        }
        std::fs::create_dir_all(dir)
            .and_then(|_| std::fs::write(&scene_file, &text))
            .map_err(|e| fail(1, format!("cannot write {}: {e}", scene_file.display())))?;
        let opts = RunOptions {
            out_dir: dir.to_path_buf(),
            progress: true,
            checkpoint_every: Some(std::time::Duration::from_secs_f64(
                DEFAULT_CHECKPOINT_SECONDS,
            )),
            label: None,
        };
        let result = if dir.join("checkpoint.json").is_file() {
            eprintln!("  resuming from its checkpoint");
            swellsph::run::resume(&opts).map(|(_, s)| s)
        } else {
            swellsph::run::run(scene, &opts)
        };
        match result {
            Ok(s) => Ok((s, false)),
            Err(RunError::Unstable(msg, _)) => Err(fail(
                3,
                format!(
                    "level ny = {} unstable: {msg}\n  (its outputs are in {})",
                    scene.resolution.ny,
                    dir.display()
                ),
            )),
            Err(e @ RunError::Resume(_)) => Err(fail(2, e.to_string())),
            Err(e) => Err(fail(1, e.to_string())),
        }
    }

    /// `swell_ratio.final`: (mean, spread).
    fn final_swell(s: &Summary) -> Option<(f64, f64)> {
        s.swell_ratio
            .as_ref()
            .and_then(|w| w.final_swell.as_ref())
            .map(|f| (f.mean, f.spread))
    }

    /// The ladder's Markdown table and its extrapolation.
    fn table(plan: &Plan, done: &[Level]) -> String {
        let mut out = format!(
            "# Ladder `{}`\n\n| ny | steps | wall time [s] | final smoothed swell | plateau spread | volume swell | outermost particles |\n|---|---|---|---|---|---|---|\n",
            plan.name
        );
        for l in done {
            let (mean, spread) = final_swell(&l.summary).unwrap_or((f64::NAN, f64::NAN));
            let outer = l.summary.swell_ratio.as_ref().map_or(f64::NAN, |w| w.mean);
            let volume = l
                .summary
                .swell_ratio
                .as_ref()
                .and_then(|w| w.volume)
                .unwrap_or(f64::NAN);
            out += &format!(
                "| {} | {} | {:.0}{} | {mean:.5} | {spread:.5} | {volume:.5} | {outer:.4} |\n",
                l.ny,
                l.summary.steps,
                l.summary.wall_seconds,
                if l.reused { " (reused)" } else { "" }
            );
        }
        let values: Vec<f64> = done
            .iter()
            .filter_map(|l| final_swell(&l.summary).map(|f| f.0))
            .collect();
        out += "\n";
        if values.len() < 3 || values.len() != done.len() {
            out += "Three levels with a final swell are needed for an observed order and an extrapolation.\n";
            return out;
        }
        let n = values.len();
        let finest = [values[n - 3], values[n - 2], values[n - 1]];
        match crate::richardson::richardson(finest, plan.ratio) {
            Some(x) => {
                out += &format!(
                    "Swell ratio {:.4} ± {:.4} (Richardson extrapolation of the three finest levels; ± the grid-convergence index, safety factor 1.25); observed order {:.2} (ratio of differences {:.3}, refinement ratio {}).\n",
                    x.extrapolated, x.gci, x.order, x.ratio, plan.ratio
                );
            }
            None => {
                out += &format!(
                    "The three finest levels do not converge monotonically (ratio of differences {:.3}): no extrapolation; the finest level gives {:.4}.\n",
                    (finest[1] - finest[0]) / (finest[2] - finest[1]),
                    finest[2]
                );
            }
        }
        out
    }
}
