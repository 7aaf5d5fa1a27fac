//! The die's observers: the swell ratio at the stations, the centreline velocity at the profile
//! station, the inlet and exit mass fluxes and the particle traffic, sampled at a fixed interval
//! into `swell.csv` and `history.csv`; the steady-state test on the mean swell; and the results
//! averaged over the last steady window. They measure and never act on the flow.

use super::summary::{DieResults, FinalSwell, Summary, SwellRatios};
use crate::checkpoint::nan_as_null;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::observe;
use crate::output::Csv;
use crate::particles::Kind;
use crate::scene::{Derived, Observers, Scene};
use crate::solver::Sph;
use serde::{Deserialize, Serialize};

/// One sample of the die time series (`history.csv`). NaN: not measurable at that time.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DieSample {
    t: f64,
    force: f64,
    #[serde(with = "nan_as_null")]
    pub(super) v_c: f64,
    #[serde(with = "nan_as_null")]
    pub(super) mean: f64,
    #[serde(with = "nan_as_null")]
    flux_in: f64,
    #[serde(with = "nan_as_null")]
    flux_out: f64,
    #[serde(with = "nan_as_null")]
    inserted_rate: f64,
    moving: usize,
    /// Swell ratio at each station (`None`: no extrudate there yet).
    ratios: Vec<Option<f64>>,
    /// Smoothed swell ratio at each station ([`observe::interface_extent`]; `None`: no fluid).
    smoothed: Vec<Option<f64>>,
    /// Volume swell over the stations' window ([`observe::window_thickness`] over H; NaN while
    /// the window is not filled, and in checkpoints written before it was measured).
    #[serde(default = "not_measured", with = "nan_as_null")]
    volume: f64,
}

/// The inlet's flux slab `(centre, width)`: one die width `w` centred on the inlet x = 0, cut
/// at the inflow buffer's upstream end x = −`buffer` where the buffer is shorter than `w/2`
/// (from about ny = 20 on the benchmark die: its buffer spans two kernel radii, 9.6 dx); past
/// that end there are no particles, and a slab reaching it reads the flux short by the missing
/// share (0.74 of it at ny = 40, measured). Where the buffer covers the half width the slab is
/// `(0, w)` exactly, as before.
fn inlet_slab(w: f64, buffer: f64) -> (f64, f64) {
    let lo = (-0.5 * w).max(-buffer);
    let hi = 0.5 * w;
    (0.5 * (lo + hi), hi - lo)
}

/// A sample's missing value.
fn not_measured() -> f64 {
    f64::NAN
}

/// What [`DieObservers::sample`] did at a step.
pub(super) enum Sampled {
    /// Not a sampling time.
    No,
    /// A sample was taken.
    Yes {
        /// The series are due to be written (every 20 samples).
        write: bool,
        /// The steady-state criterion was met for the first time.
        steady: bool,
    },
}

/// The die's observers and everything they have measured so far (saved in checkpoints).
#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DieObservers {
    /// Swell stations \[m\].
    stations: Vec<f64>,
    /// The profile station \[m\].
    x_profile: f64,
    /// Die width H \[m\].
    h_die: f64,
    /// Exit x = L \[m\].
    exit: f64,
    /// The inlet's flux slab, `(centre, width)` \[m\] ([`inlet_slab`]).
    inlet_slab: (f64, f64),
    /// Particle spacings \[m\].
    dx: f64,
    dy: f64,
    /// Particle rows across the die.
    ny: usize,
    /// Mass of one particle \[kg/m\].
    mass: f64,
    /// `[observers]` of the scene.
    config: Observers,
    /// The steady test follows the smoothed mean swell (the benchmark die) rather than the
    /// outermost particles' (the thesis's die).
    steady_on_smoothed: bool,
    /// Every sample so far.
    pub(super) samples: Vec<DieSample>,
    /// `(t, mean swell)` since the force was fixed and the start-up front left.
    steady_series: Vec<(f64, f64)>,
    next_sample: f64,
    /// Buffer particles converted to fluid so far.
    inserted: usize,
    /// Particles removed past the outflow limit so far.
    pub(super) removed: usize,
    inserted_since: usize,
    max_particles: usize,
    last_sample_t: f64,
    /// `swell.csv` so far (`t,x,ratio,mean`).
    pub(super) swell_csv: Csv,
    /// `history.csv` so far.
    pub(super) history_csv: Csv,
}

impl DieObservers {
    /// Nothing measured yet, `particles` particles at the start.
    pub(super) fn new(scene: &Scene, d: &Derived, particles: usize) -> Self {
        DieObservers {
            stations: scene.swell_stations_x(),
            x_profile: scene.profile_station_x(),
            h_die: scene.geometry.width,
            exit: scene.length(),
            inlet_slab: inlet_slab(scene.geometry.width, scene.inflow_columns() as f64 * d.dx),
            dx: d.dx,
            dy: d.dy,
            ny: scene.resolution.ny,
            mass: scene.fluid.density * d.dx * d.dy,
            config: scene.observers.clone(),
            steady_on_smoothed: scene.is_benchmark(),
            samples: Vec::new(),
            steady_series: Vec::new(),
            next_sample: scene.observers.sample_interval,
            inserted: 0,
            removed: 0,
            inserted_since: 0,
            max_particles: particles,
            last_sample_t: 0.0,
            swell_csv: Csv::new(&["t", "x", "ratio", "mean", "smoothed"]),
            history_csv: Csv::new(&[
                "t",
                "body_force",
                "centerline_velocity",
                "mean_swell",
                "mass_flux_inlet",
                "mass_flux_exit",
                "mass_flux_inserted",
                "moving_particles",
            ]),
        }
    }

    /// Adds the last step's open-boundary traffic and the particle count.
    pub(super) fn count_traffic<K: Kernel, M: FluidModel>(&mut self, solver: &Sph<K, M>) {
        let info = solver.open_info();
        self.inserted += info.converted;
        self.inserted_since += info.converted;
        self.removed += info.removed;
        self.max_particles = self.max_particles.max(solver.particles.len());
    }

    /// The window of the volume swell \[m\]: from the first station to the last (for the
    /// benchmark die, the far-field plateau).
    fn window(&self) -> (f64, f64) {
        let lo = self.stations.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self
            .stations
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }

    /// The centreline velocity at the profile station ([`observe::centerline_velocity`]);
    /// `None` when its box is empty.
    pub(super) fn centerline_velocity<K: Kernel, M: FluidModel>(
        &self,
        solver: &Sph<K, M>,
    ) -> Option<f64> {
        let p = &solver.particles;
        observe::centerline_velocity(
            &p.x,
            &p.v,
            &p.kind,
            (self.x_profile, 0.5 * self.h_die),
            (1.5 * self.dx, 0.75 * self.dy),
        )
    }

    /// At a sampling time: the swell at the stations, the fluxes and the traffic into the
    /// series, and the steady-state test (once `force_fixed` and the start-up front has left),
    /// recorded in `die`.
    pub(super) fn sample<K: Kernel, M: FluidModel>(
        &mut self,
        solver: &Sph<K, M>,
        v_c: Option<f64>,
        force_fixed: bool,
        die: &mut DieResults,
    ) -> Sampled {
        if solver.time < self.next_sample * (1.0 - 1e-12) {
            return Sampled::No;
        }
        let o = &self.config;
        self.next_sample += o.sample_interval;
        let p = &solver.particles;
        let ratios: Vec<Option<f64>> = self
            .stations
            .iter()
            .map(|&x_s| observe::swell_ratio(&p.x, &p.kind, x_s, self.dx, self.ny, self.h_die))
            .collect();
        let volume: Vec<f64> = p.mass.iter().zip(&p.rho).map(|(m, r)| m / r).collect();
        let smoothed: Vec<Option<f64>> = self
            .stations
            .iter()
            .map(|&x_s| {
                observe::interface_extent(
                    solver.kernel,
                    solver.params.h,
                    &p.x,
                    &volume,
                    &p.kind,
                    x_s,
                )
                .map(|(lo, hi)| (hi - lo) / self.h_die)
            })
            .collect();
        let (a, b) = self.window();
        let volume_swell = observe::window_thickness(&p.x, &volume, &p.kind, a, b)
            .map_or(f64::NAN, |t| t / self.h_die);
        let found: Vec<f64> = ratios.iter().flatten().copied().collect();
        let mean = if found.len() == ratios.len() {
            found.iter().sum::<f64>() / found.len() as f64
        } else {
            f64::NAN
        };
        for ((x_s, r), c) in self.stations.iter().zip(&ratios).zip(&smoothed) {
            if let Some(r) = r {
                self.swell_csv
                    .row(&[solver.time, *x_s, *r, mean, c.unwrap_or(f64::NAN)]);
            }
        }
        let vt = solver.transport_velocity();
        // Slabs one die width wide, centred on the inlet (cut to the buffer) and on the exit.
        let w = self.h_die;
        let sample = DieSample {
            t: solver.time,
            force: solver.params.body_force.x,
            v_c: v_c.unwrap_or(f64::NAN),
            mean,
            // Mass moves with the transport (XSPH) velocity, not with v.
            flux_in: observe::slab_mass_flux(
                &p.x,
                vt,
                &p.mass,
                &p.kind,
                self.inlet_slab.0,
                self.inlet_slab.1,
            ),
            flux_out: observe::slab_mass_flux(&p.x, vt, &p.mass, &p.kind, self.exit, w),
            inserted_rate: self.inserted_since as f64 * self.mass
                / (solver.time - self.last_sample_t),
            moving: p.count(Kind::Fluid) + p.count(Kind::Inflow),
            ratios,
            smoothed,
            volume: volume_swell,
        };
        self.inserted_since = 0;
        self.last_sample_t = solver.time;
        self.history_csv.row(&[
            sample.t,
            sample.force,
            sample.v_c,
            sample.mean,
            sample.flux_in,
            sample.flux_out,
            sample.inserted_rate,
            sample.moving as f64,
        ]);
        self.samples.push(sample);
        let write = self.samples.len().is_multiple_of(20);
        // Steady-state series: only once the force is fixed and the start-up front has left.
        let mut steady = false;
        let tested = if self.steady_on_smoothed {
            let c = &self.samples.last().expect("just pushed").smoothed;
            let found: Vec<f64> = c.iter().flatten().copied().collect();
            if found.len() == c.len() {
                found.iter().sum::<f64>() / found.len() as f64
            } else {
                f64::NAN
            }
        } else {
            mean
        };
        if force_fixed && self.removed > 0 && tested.is_finite() {
            self.steady_series.push((solver.time, tested));
            let change = observe::relative_change(&self.steady_series, o.steady_window);
            die.swell_change = change;
            if change.is_some_and(|c| c < o.steady_tolerance) && die.steady_at.is_none() {
                die.steady = true;
                die.steady_at = Some(solver.time);
                steady = true;
            }
        }
        Sampled::Yes { write, steady }
    }

    /// The results at the end of a run: the swell ratios and the centreline velocity averaged
    /// over the last steady window, the fluxes over the last two, the particle traffic.
    pub(super) fn results<K: Kernel, M: FluidModel>(
        &self,
        solver: &Sph<K, M>,
        summary: &mut Summary,
    ) {
        let t_now = solver.time;
        let window = self.config.steady_window;
        // Mean over the samples of the last `windows` steady windows, leaving out missing values
        // (NaN: an empty station box, a station the extrudate has not reached).
        let mean_over = |windows: f64, f: &dyn Fn(&DieSample) -> f64| {
            let (sum, n) = self
                .samples
                .iter()
                .filter(|s| s.t > t_now - windows * window)
                .map(f)
                .filter(|v| v.is_finite())
                .fold((0.0, 0usize), |(a, n), v| (a + v, n + 1));
            if n == 0 {
                f64::NAN
            } else {
                sum / n as f64
            }
        };
        let ratio: Vec<f64> = (0..self.stations.len())
            .map(|k| mean_over(1.0, &|s| s.ratios[k].unwrap_or(f64::NAN)))
            .collect();
        let mean = ratio.iter().sum::<f64>() / ratio.len() as f64;
        let smoothed: Vec<f64> = (0..self.stations.len())
            .map(|k| mean_over(1.0, &|s| s.smoothed[k].unwrap_or(f64::NAN)))
            .collect();
        let final_swell = smoothed.iter().all(|v| v.is_finite()).then(|| {
            let (lo, hi) = smoothed
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            FinalSwell {
                mean: smoothed.iter().sum::<f64>() / smoothed.len() as f64,
                spread: hi - lo,
                stations: smoothed.len(),
            }
        });
        let volume = final_swell
            .as_ref()
            .map(|_| mean_over(1.0, &|s| s.volume))
            .filter(|v| v.is_finite());
        // The station box holds a few particles, so the instantaneous value is noisy (±4 %
        // measured): report its mean over the last window.
        summary.centerline_velocity = mean_over(1.0, &|s| s.v_c);
        summary.swell_ratio = Some(SwellRatios {
            x: self.stations.clone(),
            ratio,
            mean,
            smoothed,
            final_swell,
            volume,
        });
        let die = summary.die.as_mut().expect("die results");
        // Fluxes: over both windows of the steady test (a slab's reading scatters by about 5 %
        // from sample to sample: particles enter and leave it one by one).
        die.mass_flux_inlet = mean_over(2.0, &|s| s.flux_in);
        die.mass_flux_exit = mean_over(2.0, &|s| s.flux_out);
        die.mass_flux_inserted = mean_over(2.0, &|s| s.inserted_rate);
        die.inserted = self.inserted;
        die.removed = self.removed;
        die.moving_particles =
            solver.particles.count(Kind::Fluid) + solver.particles.count(Kind::Inflow);
        die.max_particles = self.max_particles;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inlet slab is the die width about x = 0, bit for bit, where the buffer covers its
    /// upstream half, and ends at the buffer's upstream end where it does not.
    #[test]
    fn the_inlet_slab_ends_where_the_buffer_does() {
        let w = 0.01;
        assert_eq!(inlet_slab(w, 0.0096), (0.0, w));
        assert_eq!(inlet_slab(w, 0.005), (0.0, w));
        let (c, width) = inlet_slab(w, 0.0024);
        assert!((width - 0.0074).abs() < 1e-15, "{width}");
        assert!((c - 0.0013).abs() < 1e-15, "{c}");
        assert!((c - 0.5 * width + 0.0024).abs() < 1e-15);
        assert!((c + 0.5 * width - 0.005).abs() < 1e-15);
    }

    /// A sample of a checkpoint written before the volume swell was measured reads back with
    /// the volume not measured (NaN); a new sample keeps its value.
    #[test]
    fn a_sample_without_the_volume_swell_reads_back_as_not_measured() {
        let old = r#"{"t":0.1,"force":1200.0,"v_c":1.5,"mean":1.1,"flux_in":10.0,
            "flux_out":10.0,"inserted_rate":10.0,"moving":600,"ratios":[1.1],"smoothed":[1.2]}"#;
        let s: DieSample = serde_json::from_str(old).expect("an old sample reads");
        assert!(s.volume.is_nan(), "{}", s.volume);
        let new = DieSample { volume: 1.15, ..s };
        let text = serde_json::to_string(&new).unwrap();
        let back: DieSample = serde_json::from_str(&text).unwrap();
        assert_eq!(back.volume, 1.15);
    }
}
