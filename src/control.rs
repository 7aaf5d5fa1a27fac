//! Start-up controller for `forcing.target_velocity`: finds the body force that gives a target
//! centreline velocity, then holds it.

/// PI controller on the relative velocity error `e = 1 − v/v_target`:
///
/// $$ F = F_0 \left(1 + K\left(e + \frac{1}{\tau}\int_0^t e\, dt'\right)\right), \quad F \ge 0, $$
///
/// with `τ = H²/(π²ν)` the slowest viscous time of the die flow. For a first-order plant with
/// that time constant the zero of the controller cancels the pole and the closed loop settles
/// with time constant `τ/K`, without overshoot. Once the caller allows it and the error, filtered
/// over `τ` (`ē += (dt/τ)(e − ē)`: the die's station box holds few particles and its reading
/// scatters by ±4 %), has stayed below the tolerance for one `τ`, the force is frozen at
/// `F_0 (1 + K ∫e dt/τ)` (the integral part: the force at which the error vanishes).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VelocityController {
    /// Starting force F0 \[N/kg\].
    pub f0: f64,
    /// Target velocity \[m/s\].
    pub target: f64,
    /// Gain K \[–\].
    pub gain: f64,
    /// Lock tolerance on |e| \[–\].
    pub tolerance: f64,
    /// Integration time τ \[s\].
    pub tau: f64,
    integral: f64,
    filtered: f64,
    within_since: Option<f64>,
    locked: Option<(f64, f64)>,
}

impl VelocityController {
    /// A controller at t = 0.
    pub fn new(f0: f64, target: f64, gain: f64, tolerance: f64, tau: f64) -> Self {
        VelocityController {
            f0,
            target,
            gain,
            tolerance,
            tau,
            integral: 0.0,
            filtered: 0.0,
            within_since: None,
            locked: None,
        }
    }

    /// The force for the next step, given the velocity `v` measured at time `t` after a step of
    /// `dt`; `may_lock` false keeps the controller running (the die: until the extrudate has
    /// reached the outflow limit, because the exit flow changes as the extrudate forms).
    pub fn update(&mut self, t: f64, dt: f64, v: f64, may_lock: bool) -> f64 {
        if let Some((f, _)) = self.locked {
            return f;
        }
        let e = 1.0 - v / self.target;
        self.integral += e * dt / self.tau;
        self.filtered += (dt / self.tau).min(1.0) * (e - self.filtered);
        if may_lock && self.filtered.abs() < self.tolerance {
            let since = *self.within_since.get_or_insert(t);
            if t - since >= self.tau {
                let f = self.f0 * (1.0 + self.gain * self.integral).max(0.0);
                self.locked = Some((f, t));
                return f;
            }
        } else {
            self.within_since = None;
        }
        self.f0 * (1.0 + self.gain * (e + self.integral)).max(0.0)
    }

    /// `(force, time)` at which the controller locked, if it has.
    pub fn locked(&self) -> Option<(f64, f64)> {
        self.locked
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order plant τ dv/dt = G F − v with the controller's gain guess off by 30 %: the
    /// loop reaches the target within tolerance and locks at the force the plant needs.
    #[test]
    fn locks_on_the_force_a_first_order_plant_needs() {
        let (tau, g, target) = (0.01, 1.3e-3, 6.8);
        let f0 = target / (g * 1.3);
        let mut c = VelocityController::new(f0, target, 3.0, 0.01, tau);
        let (mut v, mut f, dt) = (0.0, f0, 1e-5);
        let mut t = 0.0;
        while c.locked().is_none() && t < 1.0 {
            v += dt * (g * f - v) / tau;
            t += dt;
            f = c.update(t, dt, v, true);
        }
        let (locked, at) = c.locked().expect("locks");
        // The force the plant needs is target/G; the lock tolerance is 1 % on the velocity.
        assert!((locked * g / target - 1.0).abs() < 0.01, "{locked} at {at}");
        assert!(at < 10.0 * tau, "locked at {at}");
    }
}
