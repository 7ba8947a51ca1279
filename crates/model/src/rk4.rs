//! Classical fourth-order Runge–Kutta.
//!
//! For `ẋ = f(t, x)` and step `h`:
//! `k1 = f(t, x)`, `k2 = f(t + h/2, x + h/2·k1)`, `k3 = f(t + h/2, x + h/2·k2)`,
//! `k4 = f(t + h, x + h·k3)`, `x ← x + h/6·(k1 + 2k2 + 2k3 + k4)`.
//! Local error `O(h⁵)`, global error `O(h⁴)`.

/// A first-order ODE system `ẋ = f(t, x)` on a flat state vector.
pub trait OdeSystem {
    /// Write `f(t, x)` into `dx` (same length as `x`).
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]);
}

/// Scratch buffers of one RK4 integrator (allocated once, reused every step).
#[derive(Clone, Debug, Default)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    probe: Vec<f64>,
}

impl Rk4 {
    /// Advance `x` from `t` to `t + h` in place.
    pub fn step<S: OdeSystem + ?Sized>(&mut self, system: &mut S, t: f64, h: f64, x: &mut [f64]) {
        self.stages(system, t, h, x);
        let (sixth, [k1, k2, k3, k4]) = (h / 6.0, self.slopes(x.len()));
        for i in 0..x.len() {
            x[i] = combined(x[i], [k1[i], k2[i], k3[i], k4[i]], sixth);
        }
    }

    /// The state at `t + h` from `x` at `t`, written to `next` (same length);
    /// `x` is left as it was. (Inlined, so that a caller compiled for wider
    /// vectors gets the stage sums in them.)
    #[inline(always)]
    pub fn step_to<S: OdeSystem + ?Sized>(
        &mut self,
        system: &mut S,
        t: f64,
        h: f64,
        x: &[f64],
        next: &mut [f64],
    ) {
        self.stages(system, t, h, x);
        let (sixth, [k1, k2, k3, k4]) = (h / 6.0, self.slopes(x.len()));
        let next = &mut next[..x.len()];
        for i in 0..x.len() {
            next[i] = combined(x[i], [k1[i], k2[i], k3[i], k4[i]], sixth);
        }
    }

    /// `k1 … k4` at `x`.
    #[inline(always)]
    fn stages<S: OdeSystem + ?Sized>(&mut self, system: &mut S, t: f64, h: f64, x: &[f64]) {
        let n = x.len();
        for buf in [&mut self.k1, &mut self.k2, &mut self.k3, &mut self.k4, &mut self.probe] {
            buf.resize(n, 0.0);
        }
        let half = 0.5 * h;
        system.rhs(t, x, &mut self.k1);
        axpy(&mut self.probe, x, half, &self.k1);
        system.rhs(t + half, &self.probe, &mut self.k2);
        axpy(&mut self.probe, x, half, &self.k2);
        system.rhs(t + half, &self.probe, &mut self.k3);
        axpy(&mut self.probe, x, h, &self.k3);
        system.rhs(t + h, &self.probe, &mut self.k4);
    }

    /// `k1 … k4`, each cut to the `n` states (so that the loops over them
    /// need no bounds checks and vectorize).
    #[inline(always)]
    fn slopes(&self, n: usize) -> [&[f64]; 4] {
        [&self.k1[..n], &self.k2[..n], &self.k3[..n], &self.k4[..n]]
    }
}

/// `x + h/6·(k1 + 2(k2 + k3) + k4)`, with `sixth = h/6`.
#[inline(always)]
fn combined(x: f64, [k1, k2, k3, k4]: [f64; 4], sixth: f64) -> f64 {
    x + sixth * (k1 + 2.0 * (k2 + k3) + k4)
}

/// `out = x + a·k`.
#[inline(always)]
fn axpy(out: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    for ((o, &xi), &ki) in out.iter_mut().zip(x).zip(k) {
        *o = xi + a * ki;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator `ẍ = −x`.
    struct Spring;
    impl OdeSystem for Spring {
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[1];
            dx[1] = -x[0];
        }
    }

    #[test]
    fn global_error_is_fourth_order() {
        let error = |steps: usize| {
            let mut x = [1.0, 0.0];
            let h = 2.0 / steps as f64;
            let mut rk = Rk4::default();
            for i in 0..steps {
                rk.step(&mut Spring, i as f64 * h, h, &mut x);
            }
            (x[0] - 2.0f64.cos()).abs()
        };
        let ratio = error(50) / error(100);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }
}
