//! The file writers of a run: profiles across the flow, the per-particle fields (ParaView frames,
//! `particles.csv`) and `summary.json`.

use super::summary::{io_err, RunError, Summary};
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::observe;
use crate::output::{write_atomic, Csv, Frame, VtkSeries};
use crate::solver::Sph;
use nalgebra::{Matrix2, Vector2};
use std::path::Path;

/// A profile across the flow at x = `x_s`: one row `(y, vx, Txx, Tyy, Txy, N1)` per fluid
/// particle within half a spacing of the station (minimum image), sorted by y. `T = μA + ε`.
pub(super) fn station_rows<K: Kernel, C: FluidModel>(
    solver: &Sph<K, C>,
    mu: f64,
    x_s: f64,
    dx: f64,
) -> Vec<[f64; 6]> {
    let p = &solver.particles;
    let station = Vector2::new(x_s, 0.0);
    let idx = observe::station_particles(&p.x, &p.kind, 0.5 * dx, |x| {
        solver.domain.x_ij(x, station).x
    });
    idx.into_iter()
        .map(|i| {
            let l = solver.velocity_gradient_at(i);
            let t = (l + l.transpose()) * mu + solver.elastic_stress()[i];
            [
                p.x[i].y,
                p.v[i].x,
                t[(0, 0)],
                t[(1, 1)],
                t[(0, 1)],
                t[(0, 0)] - t[(1, 1)],
            ]
        })
        .collect()
}

/// The per-particle output fields of the current state: the total extra stress
/// `T = μA + ε` and the kind code (0 fluid, 1 wall, 2 dummy, 3 inflow buffer, 4 free-surface
/// fluid).
pub(super) fn output_fields<K: Kernel, C: FluidModel>(
    solver: &Sph<K, C>,
    mu: f64,
) -> (Vec<Matrix2<f64>>, Vec<u8>) {
    let p = &solver.particles;
    let stress: Vec<Matrix2<f64>> = (0..p.len())
        .map(|i| {
            let l = solver.velocity_gradient_at(i);
            (l + l.transpose()) * mu + solver.elastic_stress()[i]
        })
        .collect();
    let kind: Vec<u8> = p
        .kind
        .iter()
        .zip(solver.surface())
        .map(|(k, &s)| if s { 4 } else { *k as u8 })
        .collect();
    (stress, kind)
}

/// One ParaView frame of the current state (fields of [`output_fields`]).
pub(super) fn write_frame<K: Kernel, C: FluidModel>(
    solver: &Sph<K, C>,
    mu: f64,
    vtk: &mut VtkSeries,
    out: &Path,
) -> Result<(), RunError> {
    let p = &solver.particles;
    let (stress, kind) = output_fields(solver, mu);
    let frame = Frame {
        x: &p.x,
        v: &p.v,
        rho: &p.rho,
        p: &p.p,
        stress: &stress,
        kind: &kind,
    };
    vtk.write(solver.time, &frame)
        .map_err(io_err(&out.join("particles.pvd")))
}

/// `particles.csv`: the current state, one row per particle,
/// `x,y [m], kind [code of output_fields], vx,vy [m/s], rho [kg/m³], p, txx, tyy, txy [Pa]`
/// (T the total extra stress). Written at the end of a die run, or at its unstable stop.
pub(super) fn write_particles<K: Kernel, C: FluidModel>(
    solver: &Sph<K, C>,
    mu: f64,
    out: &Path,
) -> Result<(), RunError> {
    let p = &solver.particles;
    let (stress, kind) = output_fields(solver, mu);
    let mut csv = Csv::new(&[
        "x", "y", "kind", "vx", "vy", "rho", "p", "txx", "tyy", "txy",
    ]);
    for i in 0..p.len() {
        let t = &stress[i];
        csv.row(&[
            p.x[i].x,
            p.x[i].y,
            f64::from(kind[i]),
            p.v[i].x,
            p.v[i].y,
            p.rho[i],
            p.p[i],
            t[(0, 0)],
            t[(1, 1)],
            t[(0, 1)],
        ]);
    }
    let path = out.join("particles.csv");
    csv.write(&path).map_err(io_err(&path))
}

/// Writes `summary.json` atomically.
pub(super) fn write_summary(out: &Path, s: &Summary) -> Result<(), RunError> {
    let path = out.join("summary.json");
    let text = serde_json::to_string_pretty(s).expect("summary serialises");
    write_atomic(&path, text.as_bytes()).map_err(io_err(&path))
}
