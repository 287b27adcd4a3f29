//! Monte Carlo error of the 2-D characteristic radius (paper Appendix B).
//!
//! N points uniform in a circle of radius R_out = 0.5 centred at (0.5, 0.5) (drawn by rejection
//! from the unit square, as the paper describes), a_g^2 = <|x - X|^2> about the centre X, and
//! a_c,2d = sqrt(2) a_g (paper Eq. 17). Over many trials, the mean and the standard deviation of
//! a_c,2d / R_out; the law sigma = k / sqrt(N) is fitted over the table.
//!
//! Asymptotics (docs/contact-model.md §5): u = r^2/R^2 is uniform on [0, 1] for a uniform disk,
//! so a_c,2d/R = sqrt(2 ubar) with Var(ubar) = 1/(12 N) (ubar = mean of u); the delta method gives
//! sigma = 1/(2 sqrt(3 N)) = 0.2887/sqrt(N) and mean = 1 - 1/(24 N) + O(N^-2).

use rand::RngExt;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// k of sigma = k / sqrt(N) as N -> infinity: 1/(2 sqrt 3) = 0.288675.
pub const K_ASYMPTOTIC: f64 = 0.288_675_134_594_812_9;

/// The paper's Table 2 particle numbers.
pub const PAPER_N_PAR: [usize; 8] = [3, 10, 30, 100, 300, 1000, 3000, 10000];

/// Mean and standard deviation of a_c,2d / R_out over trials, for one N_par.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McStats {
    /// Points per trial.
    pub n_par: usize,
    /// Trials.
    pub trials: usize,
    /// Mean of a_c,2d / R_out.
    pub mean: f64,
    /// Sample standard deviation (n - 1) of a_c,2d / R_out.
    pub std: f64,
}

/// Table 2 with the fitted error law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McTable {
    /// One row per N_par.
    pub rows: Vec<McStats>,
    /// k from least squares in log: ln k = mean(ln sigma + ln(N)/2) (equal relative weights).
    pub k_log_fit: f64,
    /// k from least squares on sigma sqrt(N) = k: k = mean(sigma sqrt(N)).
    pub k_mean_fit: f64,
    /// The asymptotic 1/(2 sqrt 3).
    pub k_asymptotic: f64,
}

/// One trial: a_c,2d / R_out for `n_par` points uniform in the circle.
fn one_trial(rng: &mut Pcg64, n_par: usize) -> f64 {
    const R_OUT: f64 = 0.5;
    let mut sum_r2 = 0.0;
    let mut n = 0;
    while n < n_par {
        let (x, y): (f64, f64) = (rng.random(), rng.random());
        let (dx, dy) = (x - 0.5, y - 0.5);
        let r2 = dx * dx + dy * dy;
        if r2 <= R_OUT * R_OUT {
            sum_r2 += r2;
            n += 1;
        }
    }
    // paper Eq. 17: a_c,2d = sqrt(2) a_g, a_g^2 = <r^2>.
    (2.0 * sum_r2 / n_par as f64).sqrt() / R_OUT
}

/// Mean and std of a_c,2d/R_out over `trials` trials of `n_par` points, seeded:
/// the stream is `Pcg64::new(seed, n_par)`, so each N_par is reproducible on its own.
/// Errors: n_par < 1 or trials < 2.
pub fn mc_error(n_par: usize, trials: usize, seed: u64) -> Result<McStats, ModelError> {
    if n_par < 1 {
        return Err(ModelError::OutOfRange {
            name: "n_par",
            value: n_par as f64,
            allowed: ">= 1".into(),
        });
    }
    if trials < 2 {
        return Err(ModelError::OutOfRange {
            name: "trials",
            value: trials as f64,
            allowed: ">= 2 (a standard deviation needs two trials)".into(),
        });
    }
    let mut rng = Pcg64::new(seed as u128, n_par as u128);
    let samples: Vec<f64> = (0..trials).map(|_| one_trial(&mut rng, n_par)).collect();
    let mean = samples.iter().sum::<f64>() / trials as f64;
    let var = samples.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (trials - 1) as f64;
    Ok(McStats {
        n_par,
        trials,
        mean,
        std: var.sqrt(),
    })
}

/// The paper's Table 2 layout for the given N_par values, with the fitted k.
pub fn mc_table(n_pars: &[usize], trials: usize, seed: u64) -> Result<McTable, ModelError> {
    if n_pars.is_empty() {
        return Err(ModelError::OutOfRange {
            name: "n_par",
            value: 0.0,
            allowed: "at least one value".into(),
        });
    }
    let rows = n_pars
        .iter()
        .map(|&n| mc_error(n, trials, seed))
        .collect::<Result<Vec<_>, _>>()?;
    let (k_log_fit, k_mean_fit) = fit_k(&rows);
    Ok(McTable {
        rows,
        k_log_fit,
        k_mean_fit,
        k_asymptotic: K_ASYMPTOTIC,
    })
}

/// (k from least squares in ln sigma, k from least squares on sigma sqrt(N)) for
/// sigma = k/sqrt(N); both weight every N_par equally.
pub fn fit_k(rows: &[McStats]) -> (f64, f64) {
    let n = rows.len() as f64;
    let scaled = || rows.iter().map(|r| r.std * (r.n_par as f64).sqrt());
    let k_log = (scaled().map(f64::ln).sum::<f64>() / n).exp();
    (k_log, scaled().sum::<f64>() / n)
}

impl McTable {
    /// The table as text in the paper's layout (N_par, mean, std), plus the fitted law.
    pub fn to_text(&self) -> String {
        let mut s =
            String::from("N_par  Mean of a_c,2d/R_out  Standard deviation of a_c,2d/R_out\n");
        for r in &self.rows {
            s.push_str(&format!(
                "{:>5}  {:>20.4}  {:>34.4}\n",
                r.n_par, r.mean, r.std
            ));
        }
        s.push_str(&format!(
            "sigma_c,2d = k/sqrt(N_par): k = {:.4} (log fit), {:.4} (mean of sigma sqrt(N)); asymptotic 1/(2 sqrt 3) = {:.4}\n",
            self.k_log_fit, self.k_mean_fit, self.k_asymptotic
        ));
        s
    }
}
