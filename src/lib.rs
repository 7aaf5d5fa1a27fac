//! # swellsph
//!
//! Verification-first 2D Smoothed Particle Hydrodynamics for viscoelastic free-surface flow:
//! extrudate (die) swell of a second-order fluid, after the MSc thesis of Sadek (Sabancı
//! University) and Sadek & Yildiz, *J. Fluids Eng.* 135 (2013).
//!
//! Layers, from the bottom:
//! - [`kernel`]: smoothing kernels behind the [`kernel::Kernel`] trait;
//! - [`neighbours`]: cell-list neighbour search and its all-pairs reference;
//! - [`operators`]: SPH gradient, divergence, Laplacian and second derivative, each with its
//!   formula and thesis equation;
//! - [`free_surface`]: free-surface detection;
//! - [`lattice`]: regular particle arrays;
//! - [`fluid`]: the fluid models behind [`fluid::FluidModel`] (Newtonian, the second-order fluid);
//! - [`methods`]: the method choices of a scene, shared by [`scene`] and [`solver`];
//! - [`particles`], [`solver`], [`run`]: particle storage, the SPH solver (WSPH by the equation
//!   of state, ISPH by projection) and the scene scripts;
//! - [`ppe`]: the pressure Poisson equation of ISPH and its solvers behind
//!   [`ppe::PressureSolver`]; [`krylov`]: the parallel, thread-count-independent BiCGSTAB behind
//!   its iterative solver and the Helmholtz systems'; [`amg`]: the algebraic-multigrid
//!   preconditioner of the pressure solve;
//! - [`observe`], [`control`]: measurements (swell, profiles, fluxes) and the start-up velocity
//!   controller;
//! - [`register`]: the claims register that ties every thesis claim to its test;
//! - [`bench`](mod@bench): whole-step benchmarks (cost per particle-step, time per pass);
//! - [`checkpoint`], [`cache`], [`code`]: checkpoint files of a run, the cache of finished runs,
//!   and the code identity both are keyed by.
//!
//! `ARCHITECTURE.md` gives each module's job, what it may use, and the path of one step.
//!
//! ## Example: the Laplacian of x² at an interior particle
//!
//! ```
//! use nalgebra::Vector2;
//! use swellsph::kernel::QuinticSpline;
//! use swellsph::lattice::interior_probe;
//! use swellsph::operators::laplacian_at;
//!
//! // A particle inside a square lattice of spacing 1 mm, h = 1.6 dx (the thesis's rule).
//! let dx = 1e-3;
//! let (block, i) = interior_probe(QuinticSpline, dx, dx, 1.6 * dx, Vector2::zeros());
//! let f = block.sample(|x| x.x * x.x);
//! let lap = laplacian_at(&block.ctx(), i, &f);
//! assert!((lap - 2.0).abs() < 2e-3 * 2.0); // lattice error ~5e-4 (claim C5)
//! ```
#![warn(missing_docs)]

pub mod amg;
pub mod analytic;
pub mod bench;
pub mod cache;
pub mod checkpoint;
pub mod code;
pub mod control;
pub mod fluid;
pub mod free_surface;
pub mod helmholtz;
pub mod kernel;
pub mod krylov;
pub mod lattice;
pub mod methods;
pub mod neighbours;
pub mod observe;
pub mod operators;
pub mod output;
pub mod particles;
pub mod ppe;
pub mod register;
pub mod run;
pub mod scene;
pub mod solver;
pub mod sweep;
