//! BCCA validation (issue 3): N - 1 contacts, no overlaps, fractal dimension 1.8-2.1 and
//! a_g consistent with N = 1.04 (a_g/r0)^1.9 (Tazaki et al. 2016, docs/physics.md §4).

use aggregate_gen::{bcca, fractal_fit};
use jkr_contact::Material;

fn check_no_overlap_and_bonds(n: usize, seed: u64) {
    let m = Material::ice();
    let agg = bcca(n, seed, &m).unwrap();
    let r0 = m.r0_cm;
    assert_eq!(agg.monomers(), n);
    assert_eq!(
        agg.state.contacts.len(),
        n - 1,
        "exactly one bond per merge"
    );
    let bonded: std::collections::HashSet<(usize, usize)> =
        agg.state.contacts.iter().map(|c| (c.i, c.j)).collect();
    let mut min_free = f64::INFINITY;
    for i in 0..n {
        for j in i + 1..n {
            let d = (agg.state.positions_cm[j] - agg.state.positions_cm[i]).length();
            if bonded.contains(&(i, j)) {
                assert!((d - 2.0 * r0).abs() < 1e-9 * r0, "bond {i}-{j} at {d}");
            } else {
                min_free = min_free.min(d);
            }
        }
    }
    assert!(
        min_free >= 2.0 * r0 * (1.0 - 1e-9),
        "overlap: min distance {min_free}"
    );
    // Connected: one component.
    assert_eq!(
        aggregate_gen::largest_connected_component(&agg).monomers(),
        n
    );
}

#[test]
fn bonds_and_no_overlaps() {
    check_no_overlap_and_bonds(512, 1);
    check_no_overlap_and_bonds(256, 2);
}

#[test]
fn fractal_dimension_and_radius_follow_tazaki_fit() {
    let m = Material::ice();
    let r0 = m.r0_cm;
    let n = 1024;
    let mut dims = Vec::new();
    for seed in 0..4 {
        let agg = bcca(n, seed, &m).unwrap();
        let growth = agg.bcca_growth.as_ref().unwrap();
        assert_eq!(growth.len(), 11, "levels 1, 2, ..., 1024");
        let fit = fractal_fit(growth, r0).unwrap();
        dims.push(fit.dimension);
        assert!(
            (1.7..=2.2).contains(&fit.dimension),
            "seed {seed}: D_f = {}",
            fit.dimension
        );
        // N = 1.04 (a_g/r0)^1.9  =>  a_g = r0 (N/1.04)^(1/1.9) = 37.5 r0 for N = 1024;
        // docs/physics.md quotes +-10% scatter between realisations; allow 20% for one draw.
        let a_g_expected = r0 * (n as f64 / 1.04).powf(1.0 / 1.9);
        let a_g = agg.info().radius_of_gyration_cm;
        assert!(
            (a_g / a_g_expected - 1.0).abs() < 0.2,
            "seed {seed}: a_g = {} r0, expected {} r0",
            a_g / r0,
            a_g_expected / r0
        );
    }
    let mean = dims.iter().sum::<f64>() / dims.len() as f64;
    assert!((1.8..=2.1).contains(&mean), "mean D_f = {mean}");
}
