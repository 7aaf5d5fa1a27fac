//! The run guard: what makes a step unstable, and the checks after every step.

use super::Sph;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::neighbours::NeighbourError;
use crate::particles::Kind;
use crate::ppe::SolveError;
use nalgebra::Vector2;

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Instability {
    /// A field became NaN or infinite, or left its allowed range.
    #[error("step {step}, t = {time:.6e} s: particle {particle} ({kind:?}) at x = {x:.4e} m, y = {y:.4e} m: {field} = {value:e} ({why})")]
    Field {
        /// Step number (1-based) that produced the value.
        step: usize,
        /// Time after the step \[s\].
        time: f64,
        /// Particle index.
        particle: usize,
        /// Its kind.
        kind: Kind,
        /// Its position \[m\] (NaN when the position itself is not finite).
        x: f64,
        /// \[m\]
        y: f64,
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What is wrong.
        why: &'static str,
    },
    /// The neighbour search failed (e.g. a particle far outside the flow).
    #[error("step {step}: neighbour search: {source}")]
    Neighbours {
        /// Step number.
        step: usize,
        /// The search error.
        source: NeighbourError,
    },
    /// The semi-implicit velocity solve failed ([`crate::helmholtz`]).
    #[error("step {step}, t = {time:.6e} s: semi-implicit velocity solve ({unknowns} unknowns): {source}")]
    Helmholtz {
        /// Step number.
        step: usize,
        /// Time at the start of the step \[s\].
        time: f64,
        /// Unknowns of the system.
        unknowns: usize,
        /// The solver's error.
        source: SolveError,
    },
    /// The pressure Poisson equation could not be solved (ISPH).
    #[error(
        "step {step}, t = {time:.6e} s: pressure Poisson equation ({unknowns} unknowns): {source}"
    )]
    Pressure {
        /// Step number.
        step: usize,
        /// Time at the start of the step \[s\].
        time: f64,
        /// Unknowns of the system.
        unknowns: usize,
        /// The solver's error.
        source: SolveError,
    },
}

/// See [`Sph::escape_box`]; `outlet_x`: the outflow limit of a die, if any.
pub(super) fn escape_box(
    x: &[Vector2<f64>],
    outlet_x: Option<f64>,
) -> (Vector2<f64>, Vector2<f64>) {
    let mut lo = Vector2::repeat(f64::INFINITY);
    let mut hi = Vector2::repeat(f64::NEG_INFINITY);
    for p in x {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let margin = Vector2::repeat(0.5 * (hi - lo).max());
    let mut hi = hi + margin;
    if let Some(outlet) = outlet_x {
        hi.x = hi.x.max(outlet + margin.x);
    }
    (lo - margin, hi)
}

impl<K: Kernel, M: FluidModel> Sph<K, M> {
    /// The box a fluid particle must stay in (`lo`, `hi`) \[m\]; one outside it has escaped
    /// (the run guard stops the run). It is the bounding box of the initial particles (fluid and
    /// walls) widened on every side by half its larger side, and for a die reaching at least
    /// that margin past its outflow limit: for the thesis's die half the die's length beside it
    /// (its outflow limit lies inside that), for the benchmark die's short die and long
    /// extrudate the outflow limit plus the margin, for the Poiseuille channel half its width
    /// beyond each wall. Far beyond anything a
    /// sound flow does (the jet swells by tens of per cent of the die height), near enough to
    /// stop the run before the neighbour search is asked for millions of empty cells.
    pub fn escape_box(&self) -> (Vector2<f64>, Vector2<f64>) {
        self.escape_box
    }

    /// The run guard, after each step of `dt` \[s\]: every velocity and position finite, every
    /// fluid particle inside [`escape_box`](Self::escape_box), the density (WSPH) or number
    /// density (ISPH) within `max_density_deviation`, and the Courant number of the fixed step at
    /// the fastest fluid particle, `Δt (c + |v|max)/h` (ISPH: `Δt |v|max/h`), at most 1: beyond
    /// it the step the flow now needs has fallen below the one in use, and a particle crosses
    /// more than a smoothing length per step (the scene's step is derived with CFL numbers of
    /// 0.125 and 0.175 at the reference speed, so a sound run stays far below 1).
    pub(super) fn guard(&mut self, dt: f64) -> Result<(), Instability> {
        let n0 = self.projection.as_ref().and_then(|p| p.n0);
        let p = &self.particles;
        let mut fluid_max: f64 = 0.0;
        let (mut v_max, mut fastest) = (0.0f64, None);
        let (lo, hi) = self.escape_box;
        let bad = |particle: usize, field, value, why| Instability::Field {
            step: self.steps,
            time: self.time,
            particle,
            kind: p.kind[particle],
            x: p.x[particle].x,
            y: p.x[particle].y,
            field,
            value,
            why,
        };
        for i in 0..p.len() {
            if !(p.v[i].x.is_finite() && p.v[i].y.is_finite()) {
                return Err(bad(i, "velocity", p.v[i].norm(), "not finite"));
            }
            if !(p.x[i].x.is_finite() && p.x[i].y.is_finite()) {
                return Err(bad(i, "position", p.x[i].norm(), "not finite"));
            }
            if p.kind[i] == Kind::Fluid {
                let x = p.x[i];
                if x.x < lo.x || x.x > hi.x || x.y < lo.y || x.y > hi.y {
                    let out = (lo.x - x.x).max(x.x - hi.x).max(lo.y - x.y).max(x.y - hi.y);
                    return Err(bad(
                        i,
                        "distance outside the escape box",
                        out,
                        "a fluid particle left the domain",
                    ));
                }
                let speed = p.v[i].norm();
                if speed > v_max {
                    (v_max, fastest) = (speed, Some(i));
                }
            }
            if let Some(n0) = n0 {
                // ISPH: ρ = ρ0; the number density off the free surface: compression anywhere,
                // expansion only where the support is full (a particle about to leave the
                // surface, e.g. at the jet's front, thins out without anything going wrong).
                let dev = self.number_density[i] / n0 - 1.0;
                let limit = self.params.max_density_deviation;
                let full = || {
                    !self
                        .neighbours
                        .of(i)
                        .iter()
                        .any(|&j| self.surface[j as usize])
                };
                if p.kind[i] == Kind::Fluid
                    && !self.surface[i]
                    && (dev.is_nan() || dev > limit || (dev < -limit && full()))
                {
                    return Err(bad(
                        i,
                        "number density",
                        self.number_density[i],
                        "|n/n0 − 1| beyond solver.max_density_deviation",
                    ));
                }
                continue;
            }
            let dev = (p.rho[i] - self.params.rho0).abs() / self.params.rho0;
            if p.kind[i] == Kind::Fluid {
                fluid_max = fluid_max.max(dev);
            }
            if dev.is_nan() || dev > self.params.max_density_deviation {
                return Err(bad(
                    i,
                    "density",
                    p.rho[i],
                    "density deviation beyond solver.max_density_deviation",
                ));
            }
        }
        if let Some(i) = fastest {
            let c = if n0.is_some() { 0.0 } else { self.params.c };
            let courant = dt * (c + v_max) / self.params.h;
            if courant > 1.0 {
                return Err(bad(
                    i,
                    "Courant number",
                    courant,
                    "the fixed step exceeds the CFL bound at this particle's speed",
                ));
            }
        }
        if let Some(last) = self.last_projection() {
            fluid_max = last.max_number_density_drift;
        }
        self.max_density_deviation_seen = self.max_density_deviation_seen.max(fluid_max);
        Ok(())
    }

    /// Largest |ρ − ρ0|/ρ0 over fluid particles at the end of any step so far (tracked by the
    /// run guard, which scans every particle anyway); ISPH: the largest number-density drift
    /// [`super::ProjectionStep::max_number_density_drift`].
    pub fn max_density_deviation_seen(&self) -> f64 {
        self.max_density_deviation_seen
    }
}
