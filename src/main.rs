//! `swellsph`: command-line entry point.
//!
//! Until the die-swell scene exists, the default command runs the foundation report: the
//! kernels' normalisation, the operators' accuracy on the thesis's particle arrays, a neighbour
//! search on a die-sized particle set, and the claims register's status.

use clap::{Parser, Subcommand};
use nalgebra::{Matrix2, Vector2};
use std::time::Instant;
use swellsph::kernel::{CubicSpline, Kernel, QuinticSpline, WendlandC2};
use swellsph::lattice::{interior_probe, rectangular};
use swellsph::neighbours::{CellList, Domain, NeighbourList};
use swellsph::operators::{gradient_at, laplacian_at, second_derivative_at};
use swellsph::register::{render_markdown, Register};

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

#[derive(Subcommand)]
enum Command {
    /// Foundation report: kernels, operator accuracy, neighbour search, claims status (default).
    Report,
    /// Print the claims register (Markdown) embedded in this binary.
    Register,
}

fn kernel_row<K: Kernel>(k: K) {
    // ∫W dA by a midpoint grid sum at spacing h/100 (h = 1).
    let n = (k.support() * 100.0).ceil() as i64;
    let d = 0.01;
    let mut total = 0.0;
    for a in -n..n {
        for b in -n..n {
            let (x, y) = ((a as f64 + 0.5) * d, (b as f64 + 0.5) * d);
            total += k.w((x * x + y * y).sqrt(), 1.0);
        }
    }
    println!(
        "  {:<12} support {:.0}h   W(0)·h² = {:.6}   ∫W dA − 1 = {:+.2e}",
        K::NAME,
        k.support(),
        k.w(0.0, 1.0),
        total * d * d - 1.0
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
    println!("(the die-swell scene is not built yet; this run exercises the foundation)\n");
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

fn main() {
    let cli = Cli::parse();
    match cli.command.unwrap_or(Command::Report) {
        Command::Report => report(),
        Command::Register => print!("{}", render_markdown(&Register::embedded())),
    }
}
