//! Running a scene: the scene cases that assemble geometry, material, particles, methods and
//! observers from a validated [`Scene`], and the one time loop that drives them.
//!
//! - [`setup`](self): the solver of a scene (parameters, particles, pressure solver);
//! - `time_loop`: the loop (outputs at the output times, progress, checkpoints, steady stop,
//!   failure record), generic over a scene family's `Case`;
//! - `channel`, `die`: the scene families, each a script (geometry, material, particles, methods,
//!   observers, loop) and its case; `observers`: the die's measurements;
//! - `outputs`: the file writers; `summary`: `summary.json` and [`RunError`].

mod channel;
mod die;
mod observers;
mod options;
mod outputs;
mod setup;
mod summary;
mod time_loop;

pub use options::RunOptions;
pub use setup::{sample_ppe, scene_solver};
pub use summary::{
    ChannelResults, Counts, DieResults, Failure, PassSeconds, PpeSummary, RunError, Summary,
    SwellRatios,
};
pub use time_loop::output_times;

use crate::checkpoint::{self, CheckpointError};
use crate::fluid::Newtonian;
use crate::kernel::{CubicSpline, KernelChoice, QuinticSpline, WendlandC2};
use crate::scene::{Model, Scene};
use serde::Deserialize;

/// Runs a validated scene, writing its outputs into `opts.out_dir`.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<Summary, RunError> {
    dispatch(scene, opts, false)
}

/// Continues the run whose checkpoint is in `opts.out_dir` (written by a run with
/// `opts.checkpoint_every`), to the same outputs, bit for bit, as the run would have written
/// without the interruption (`summary.json`'s wall times and thread count excepted; with
/// `solver.ppe.method = "lu"` the `symbolic_reused` flag of the first solve after the resume
/// reads 0, the symbolic factorisation being redone, not saved). Returns the scene and the
/// summary.
pub fn resume(opts: &RunOptions) -> Result<(Scene, Summary), RunError> {
    let scene = checkpoint_scene(&opts.out_dir)?;
    let summary = dispatch(&scene, opts, true)?;
    Ok((scene, summary))
}

/// The (validated) scene of the checkpoint in `out_dir`, written by this code.
pub fn checkpoint_scene(out_dir: &std::path::Path) -> Result<Scene, RunError> {
    /// The scene of a checkpoint (the rest of its state is read by the scene's case, whose
    /// types depend on the scene).
    #[derive(Deserialize)]
    struct SceneOf {
        scene: Scene,
    }
    let path = out_dir.join(checkpoint::FILE);
    let SceneOf { scene } = checkpoint::read(&path)?;
    scene.validate().map_err(|e| {
        RunError::Resume(CheckpointError::Inconsistent {
            path: path.clone(),
            reason: format!("its scene is invalid: {e}"),
        })
    })?;
    Ok(scene)
}

/// Runs `scene`, from rest or (`resume`) from the checkpoint in `opts.out_dir`.
fn dispatch(scene: &Scene, opts: &RunOptions, resume: bool) -> Result<Summary, RunError> {
    let second_order = scene.second_order_fluid();
    let newtonian = Newtonian {
        mu: scene.fluid.viscosity,
    };
    // Monomorphise the hot loops for the chosen kernel and fluid model.
    macro_rules! go {
        ($k:expr) => {
            match (scene.is_die(), scene.fluid.model) {
                (false, Model::Newtonian) => channel::run(scene, $k, newtonian, opts, resume),
                (false, Model::SecondOrder) => channel::run(scene, $k, second_order, opts, resume),
                (true, Model::Newtonian) => die::run(scene, $k, newtonian, opts, resume),
                (true, Model::SecondOrder) => die::run(scene, $k, second_order, opts, resume),
            }
        };
    }
    match scene.resolution.kernel {
        KernelChoice::Quintic => go!(QuinticSpline),
        KernelChoice::Cubic => go!(CubicSpline),
        KernelChoice::WendlandC2 => go!(WendlandC2),
    }
}
