//! The identity of the code that computes a run, shared by the run cache ([`crate::cache`]) and
//! the checkpoints ([`crate::checkpoint`]).

/// The identity of the solver code: an FNV-1a hash of the library's sources and of
/// `Cargo.lock`, computed by the build script. Front-end code (`src/bin/`, `src/main.rs`) is not
/// part of it: it does not change what a run writes.
pub const CODE_ID: &str = env!("SWELLSPH_CODE_ID");
