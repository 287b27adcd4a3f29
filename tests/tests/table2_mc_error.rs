//! Paper Table 2: Monte Carlo mean and standard deviation of a_c,2d / R_out for N_par points
//! uniform in a circle, 100 trials each (paper Appendix B).
//!
//! The paper's numbers are one realisation of 100 trials, and so are ours: a sample standard
//! deviation from 100 trials scatters by 1/sqrt(2 * 99) = 7 % (relative), and the difference of
//! two independent ones by 10 %. The tolerance on the std is therefore 30 % (3 sigma), and on the
//! mean 3 * (std / sqrt(100)) * sqrt(2) plus the paper's printed rounding.

use contact_model::{mc_table, montecarlo::PAPER_N_PAR};

/// (N_par, mean, std) as printed in the paper's Table 2.
const PAPER_TABLE_2: [(usize, f64, f64); 8] = [
    (3, 0.97, 0.17),
    (10, 0.993, 0.092),
    (30, 1.004, 0.052),
    (100, 0.998, 0.029),
    (300, 1.001, 0.015),
    (1000, 1.000, 0.010),
    (3000, 1.0004, 0.0054),
    (10000, 1.0003, 0.0028),
];

#[test]
fn monte_carlo_table_reproduces_paper_table_2() {
    let table = mc_table(&PAPER_N_PAR, 100, 2025).unwrap();
    assert_eq!(table.rows.len(), PAPER_TABLE_2.len());
    for (row, &(n, mean, std)) in table.rows.iter().zip(PAPER_TABLE_2.iter()) {
        assert_eq!(row.n_par, n);
        assert!(
            ((row.std - std) / std).abs() < 0.30,
            "N = {n}: std {} vs paper {std}",
            row.std
        );
        let mean_tol = 3.0 * std / 10.0 * 2f64.sqrt() + 5e-3;
        assert!(
            (row.mean - mean).abs() < mean_tol,
            "N = {n}: mean {} vs paper {mean}",
            row.mean
        );
    }
    // Paper Eq. B1: sigma = 0.29 / sqrt(N); the fitted k must agree to the paper's two digits.
    assert!(
        (table.k_log_fit - 0.29).abs() < 0.015,
        "k = {}",
        table.k_log_fit
    );
}
