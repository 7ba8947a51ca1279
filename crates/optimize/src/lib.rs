#![doc = include_str!("../README.md")]
//!
//! # In the code
//!
//! Each generation samples `λ` candidates `xₖ = m + σ B D zₖ`, `zₖ ~ N(0, I)`,
//! where `C = B D² Bᵀ` is the covariance; the caller evaluates them and
//! [`CmaEs::tell`]s the costs back. The `μ = ⌊λ/2⌋` best give the new mean
//! `m' = Σ wᵢ x_{i:λ}`, and with `y_w = (m' − m)/σ`:
//!
//! ```text
//! p_σ ← (1 − c_σ) p_σ + √(c_σ (2 − c_σ) μ_eff) C^{−1/2} y_w
//! p_c ← (1 − c_c) p_c + h_σ √(c_c (2 − c_c) μ_eff) y_w
//! C   ← (1 − c₁ − c_μ + (1 − h_σ) c₁ c_c (2 − c_c)) C + c₁ p_c p_cᵀ + c_μ Σ wᵢ yᵢ yᵢᵀ
//! σ   ← σ exp(min(1, (c_σ / d_σ)(‖p_σ‖ / E‖N(0, I)‖ − 1)))
//! ```
//!
//! Candidates the caller changed before evaluating (e.g. folded into bounds
//! with [`reflect`]) may be told instead of the sampled ones: their steps
//! `yᵢ = (xᵢ − m)/σ` are recomputed and, as Hansen recommends for injected
//! solutions, shortened to a Mahalanobis length of at most `√n + 2n/(n + 2)`.

use serpens_model::random::SplitMix64;

/// The strategy's state between generations.
#[derive(Clone, Debug)]
pub struct CmaEs {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    mean: Vec<f64>,
    sigma: f64,
    /// Covariance `C`, row-major `n × n`.
    covariance: Vec<f64>,
    /// Eigenvectors of `C`, as columns (row-major `n × n`).
    basis: Vec<f64>,
    /// Square roots of the eigenvalues of `C`.
    scales: Vec<f64>,
    p_sigma: Vec<f64>,
    p_c: Vec<f64>,
    generation: usize,
    rng: SplitMix64,
}

/// The default population `λ = 4 + ⌊3 ln n⌋`.
pub fn default_population(n: usize) -> usize {
    4 + (3.0 * (n.max(1) as f64).ln()).floor() as usize
}

/// `x` folded into `[0, 1]` by reflection at its ends (periodically: a
/// coordinate far outside lands where a mirror at 0 and 1 would put it).
pub fn reflect(x: f64) -> f64 {
    let t = x.rem_euclid(2.0);
    if t > 1.0 { 2.0 - t } else { t }
}

impl CmaEs {
    /// A search starting at `mean` with step size `sigma`, `population`
    /// candidates per generation (at least 2; `None`: [`default_population`]),
    /// drawing from `seed`.
    ///
    /// # Panics
    /// If `mean` is empty, `sigma` is not positive and finite, or the population is below 2.
    pub fn new(mean: Vec<f64>, sigma: f64, population: Option<usize>, seed: u64) -> CmaEs {
        let n = mean.len();
        assert!(n > 0, "CMA-ES needs at least one coordinate");
        assert!(sigma > 0.0 && sigma.is_finite(), "the step size must be positive, got {sigma}");
        let lambda = population.unwrap_or_else(|| default_population(n));
        assert!(lambda >= 2, "CMA-ES needs a population of at least 2, got {lambda}");
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu).map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln()).collect();
        let total: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let nf = n as f64;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu = (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let identity: Vec<f64> = (0..n * n).map(|k| if k / n == k % n { 1.0 } else { 0.0 }).collect();
        CmaEs {
            n,
            lambda,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            mean,
            sigma,
            covariance: identity.clone(),
            basis: identity,
            scales: vec![1.0; n],
            p_sigma: vec![0.0; n],
            p_c: vec![0.0; n],
            generation: 0,
            rng: SplitMix64(seed),
        }
    }

    /// Candidates per generation, `λ`.
    pub fn population(&self) -> usize {
        self.lambda
    }

    /// The distribution's mean `m`: the best estimate of the optimum.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The step size `σ`.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Generations told so far.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// The standard deviation of the search distribution along each
    /// coordinate, `σ √C_ii`.
    pub fn spread(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.sigma * self.covariance[i * self.n + i].sqrt()).collect()
    }

    /// This generation's `λ` candidates, `xₖ = m + σ B D zₖ`.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.n;
        (0..self.lambda)
            .map(|_| {
                let z: Vec<f64> = (0..n).map(|_| self.rng.next_normal()).collect();
                (0..n)
                    .map(|i| {
                        let step: f64 = (0..n).map(|j| self.basis[i * n + j] * self.scales[j] * z[j]).sum();
                        self.mean[i] + self.sigma * step
                    })
                    .collect()
            })
            .collect()
    }

    /// `C^{−1/2} v = B D⁻¹ Bᵀ v`.
    fn whiten(&self, v: &[f64]) -> Vec<f64> {
        let n = self.n;
        let projected: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| self.basis[i * n + j] * v[i]).sum::<f64>() / self.scales[j])
            .collect();
        (0..n).map(|i| (0..n).map(|j| self.basis[i * n + j] * projected[j]).sum()).collect()
    }

    /// Update the distribution from the costs of `candidates` (lower is
    /// better; NaN ranks last); the candidates are this generation's from
    /// [`ask`](Self::ask), possibly moved by the caller.
    ///
    /// # Panics
    /// If the counts differ from the population or a candidate has the wrong length.
    pub fn tell(&mut self, candidates: &[Vec<f64>], costs: &[f64]) {
        let (n, nf) = (self.n, self.n as f64);
        assert_eq!(candidates.len(), self.lambda, "tell needs one candidate per member of the population");
        assert_eq!(costs.len(), self.lambda, "tell needs one cost per candidate");
        assert!(candidates.iter().all(|c| c.len() == n), "every candidate has {n} coordinates");
        let mut order: Vec<usize> = (0..self.lambda).collect();
        // A stable sort: ties keep candidate order. NaN (a failed evaluation) ranks last.
        order.sort_by(|&a, &b| match (costs[a].is_nan(), costs[b].is_nan()) {
            (false, false) => costs[a].total_cmp(&costs[b]),
            (a_failed, b_failed) => a_failed.cmp(&b_failed),
        });
        // Steps of the best μ, each at most the Mahalanobis length of a typical sample.
        let longest = nf.sqrt() + 2.0 * nf / (nf + 2.0);
        let steps: Vec<Vec<f64>> = order[..self.weights.len()]
            .iter()
            .map(|&k| {
                let y: Vec<f64> = (0..n).map(|i| (candidates[k][i] - self.mean[i]) / self.sigma).collect();
                let length = norm(&self.whiten(&y));
                let shrink = if length > longest { longest / length } else { 1.0 };
                y.iter().map(|v| v * shrink).collect()
            })
            .collect();
        let y_w: Vec<f64> =
            (0..n).map(|i| self.weights.iter().zip(&steps).map(|(w, y)| w * y[i]).sum()).collect();
        for i in 0..n {
            self.mean[i] += self.sigma * y_w[i];
        }
        let whitened = self.whiten(&y_w);
        let cs = self.c_sigma;
        let kick = (cs * (2.0 - cs) * self.mu_eff).sqrt();
        for i in 0..n {
            self.p_sigma[i] = (1.0 - cs) * self.p_sigma[i] + kick * whitened[i];
        }
        self.generation += 1;
        let ps_norm = norm(&self.p_sigma);
        let unbiased = ps_norm / (1.0 - (1.0 - cs).powi(2 * self.generation as i32)).sqrt() / self.chi_n;
        let h_sigma = if unbiased < 1.4 + 2.0 / (nf + 1.0) { 1.0 } else { 0.0 };
        let cc = self.c_c;
        let kick = h_sigma * (cc * (2.0 - cc) * self.mu_eff).sqrt();
        for i in 0..n {
            self.p_c[i] = (1.0 - cc) * self.p_c[i] + kick * y_w[i];
        }
        let keep = 1.0 - self.c_1 - self.c_mu + (1.0 - h_sigma) * self.c_1 * cc * (2.0 - cc);
        for i in 0..n {
            for j in 0..=i {
                let rank_mu: f64 = self.weights.iter().zip(&steps).map(|(w, y)| w * y[i] * y[j]).sum();
                let value = keep * self.covariance[i * n + j]
                    + self.c_1 * self.p_c[i] * self.p_c[j]
                    + self.c_mu * rank_mu;
                self.covariance[i * n + j] = value;
                self.covariance[j * n + i] = value;
            }
        }
        self.sigma *= ((cs / self.d_sigma) * (ps_norm / self.chi_n - 1.0)).min(1.0).exp();
        let (values, basis) = jacobi_eigen(&self.covariance, n);
        // A covariance that lost its positive definiteness to rounding keeps a tiny floor.
        let floor = values.iter().copied().fold(0.0, f64::max) * 1e-20;
        self.scales = values.iter().map(|v| v.max(floor).max(f64::MIN_POSITIVE).sqrt()).collect();
        self.basis = basis;
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Eigenvalues and eigenvectors (columns of a row-major `n × n`) of the
/// symmetric `a`, by cyclic Jacobi rotations until the off-diagonal is
/// negligible (at most 100 sweeps).
fn jacobi_eigen(a: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut a = a.to_vec();
    let mut v: Vec<f64> = (0..n * n).map(|k| if k / n == k % n { 1.0 } else { 0.0 }).collect();
    for _ in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * n + j].powi(2))
            .sum();
        let diagonal: f64 = (0..n).map(|i| a[i * n + i].powi(2)).sum();
        if off <= 1e-30 * diagonal.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k * n + p], a[k * n + q]);
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i * n + i]).collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Run `generations` of CMA-ES on `cost` from `start`; the best cost seen.
    fn minimise(
        cost: impl Fn(&[f64]) -> f64,
        start: Vec<f64>,
        sigma: f64,
        generations: usize,
        seed: u64,
    ) -> (f64, CmaEs) {
        let mut es = CmaEs::new(start, sigma, None, seed);
        let mut best = f64::INFINITY;
        for _ in 0..generations {
            let candidates = es.ask();
            let costs: Vec<f64> = candidates.iter().map(|c| cost(c)).collect();
            best = costs.iter().copied().fold(best, f64::min);
            es.tell(&candidates, &costs);
        }
        (best, es)
    }

    #[test]
    fn the_constants_are_hansens() {
        let es = CmaEs::new(vec![0.0; 10], 0.5, None, 1);
        assert_eq!(es.population(), 10, "λ = 4 + ⌊3 ln 10⌋");
        assert_eq!(es.weights.len(), 5);
        assert!((es.weights.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(es.weights.windows(2).all(|w| w[0] > w[1]), "weights decrease with rank");
        // μ_eff of λ = 10 (purecma prints 3.1672…).
        assert!((es.mu_eff - 3.1672).abs() < 1e-3, "μ_eff {}", es.mu_eff);
        assert!((es.chi_n - 3.0847).abs() < 1e-3, "E‖N(0, I₁₀)‖ {}", es.chi_n);
    }

    #[test]
    fn the_eigendecomposition_reassembles_its_matrix() {
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 1.0];
        let (values, v) = jacobi_eigen(&a, 3);
        for i in 0..3 {
            for j in 0..3 {
                let rebuilt: f64 = (0..3).map(|k| v[i * 3 + k] * values[k] * v[j * 3 + k]).sum();
                assert!((rebuilt - a[i * 3 + j]).abs() < 1e-12, "({i}, {j}): {rebuilt}");
            }
        }
    }

    #[test]
    fn it_finds_the_minimum_of_an_ill_conditioned_ellipsoid() {
        // f(x) = Σ 10^(6 i/(n−1)) xᵢ²: axis scales a thousand apart, only a
        // learned covariance gets to 1e-10 in a few hundred generations.
        let cost =
            |x: &[f64]| x.iter().enumerate().map(|(i, v)| 10f64.powf(6.0 * i as f64 / 4.0) * v * v).sum();
        let (best, es) = minimise(cost, vec![1.0; 5], 0.5, 400, 3);
        assert!(best < 1e-10, "best {best}");
        assert!(es.mean().iter().all(|m| m.abs() < 1e-4), "mean {:?}", es.mean());
    }

    #[test]
    fn it_finds_the_rosenbrock_valley_minimum() {
        let cost = |x: &[f64]| {
            x.windows(2).map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2)).sum()
        };
        let (best, es) = minimise(cost, vec![0.0; 4], 0.3, 600, 11);
        assert!(best < 1e-8, "best {best}");
        assert!(es.mean().iter().all(|m| (m - 1.0).abs() < 1e-3), "mean {:?}", es.mean());
    }

    #[test]
    fn a_seed_gives_the_same_bits_and_another_seed_other_candidates() {
        let cost = |x: &[f64]| x.iter().map(|v| (v - 0.3).powi(2)).sum();
        let (a, es_a) = minimise(cost, vec![0.5; 3], 0.2, 30, 42);
        let (b, es_b) = minimise(cost, vec![0.5; 3], 0.2, 30, 42);
        let (_, es_c) = minimise(cost, vec![0.5; 3], 0.2, 30, 43);
        assert_eq!(a.to_bits(), b.to_bits());
        assert_eq!(es_a.mean(), es_b.mean());
        assert_ne!(es_a.mean(), es_c.mean());
    }

    #[test]
    fn failed_evaluations_rank_last() {
        // Every other candidate fails: the mean still moves to the optimum.
        let mut es = CmaEs::new(vec![0.8, 0.8], 0.2, Some(8), 5);
        for _ in 0..150 {
            let candidates = es.ask();
            let costs: Vec<f64> = candidates
                .iter()
                .enumerate()
                .map(|(k, c)| if k % 2 == 1 { f64::NAN } else { c.iter().map(|v| (v - 0.1).powi(2)).sum() })
                .collect();
            es.tell(&candidates, &costs);
        }
        assert!(es.mean().iter().all(|m| (m - 0.1).abs() < 1e-4), "mean {:?}", es.mean());
    }

    #[test]
    fn reflected_candidates_keep_the_search_in_the_box() {
        // The optimum of a cost outside [0, 1]² lies at its corner (1, 0).
        let mut es = CmaEs::new(vec![0.5, 0.5], 0.3, None, 9);
        for _ in 0..200 {
            let candidates: Vec<Vec<f64>> =
                es.ask().into_iter().map(|c| c.into_iter().map(reflect).collect()).collect();
            let costs: Vec<f64> =
                candidates.iter().map(|c| (c[0] - 2.0).powi(2) + (c[1] + 1.0).powi(2)).collect();
            es.tell(&candidates, &costs);
        }
        let m = es.mean();
        assert!((m[0] - 1.0).abs() < 1e-3 && m[1].abs() < 1e-3, "mean {m:?}");
        assert!(es.sigma().is_finite());
    }

    #[test]
    fn reflection_folds_the_line_into_the_unit_interval() {
        assert_eq!(reflect(0.25), 0.25);
        assert_eq!(reflect(1.25), 0.75);
        assert_eq!(reflect(-0.25), 0.25);
        assert_eq!(reflect(2.5), 0.5);
        assert_eq!(reflect(-1.5), 0.5);
        assert_eq!(reflect(1.0), 1.0);
    }
}
