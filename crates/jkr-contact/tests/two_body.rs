//! Two-monomer dynamics on the engine: sticking threshold, rebound speed, time-step
//! convergence, extremes, normal oscillation.

use glam::DVec3;
use jkr_contact::two_body::{run_pair_collision, Outcome, PairCollision};
use jkr_contact::{Boundary, Engine, EngineConfig, Material, State};

fn collide(m: &Material, v: f64, dt_over_tc: f64) -> jkr_contact::two_body::PairCollisionResult {
    let p = PairCollision {
        dt_over_tc,
        ..PairCollision::head_on(v)
    };
    run_pair_collision(m, p).unwrap()
}

/// Bisection of the head-on sticking threshold (cm/s) between `lo` (sticks) and `hi`.
fn sticking_threshold(m: &Material, dt_over_tc: f64, mut lo: f64, mut hi: f64) -> f64 {
    assert_eq!(collide(m, lo, dt_over_tc).outcome, Outcome::Stick);
    assert_eq!(collide(m, hi, dt_over_tc).outcome, Outcome::Bounce);
    while hi - lo > 1e-4 * hi {
        let mid = 0.5 * (lo + hi);
        match collide(m, mid, dt_over_tc).outcome {
            Outcome::Stick => lo = mid,
            _ => hi = mid,
        }
    }
    0.5 * (lo + hi)
}

/// Issue 2 §3 / docs/physics.md §6.1: the undamped head-on sticking threshold equals the speed
/// whose kinetic energy (1/2)(m0/2)v^2 is the make/break cycle loss 0.9355 F_c delta_c
/// (ice 5.95 m/s, silicate 0.49 m/s). Tolerance 1 % (issue 2); measured 0.03 % (ice) at the
/// default dt, see docs/validation.md.
#[test]
fn sticking_threshold_matches_cycle_energy() {
    for m in [Material::ice(), Material::silicate()] {
        let c = m.constants().unwrap();
        let v = sticking_threshold(
            &m,
            jkr_contact::engine::DEFAULT_DT_OVER_TC,
            0.8 * c.v_stick_cm_s,
            1.2 * c.v_stick_cm_s,
        );
        let rel = (v - c.v_stick_cm_s) / c.v_stick_cm_s;
        eprintln!(
            "{}: v_stick simulated {v:.3} cm/s, model {:.3} cm/s, rel {rel:.2e}",
            m.name, c.v_stick_cm_s
        );
        assert!(rel.abs() < 0.01, "{}: {v} vs {}", m.name, c.v_stick_cm_s);
    }
    // docs/physics.md quotes "ice 5.95 m/s".
    let ice = Material::ice().constants().unwrap();
    assert!((ice.v_stick_cm_s - 595.0).abs() < 0.01 * 595.0);
}

/// Above the threshold the rebound speed is sqrt(v^2 - v_stick^2) (energy: the only loss is
/// one make/break cycle; docs/physics.md §6.1). Tolerance 1 % of v_after.
#[test]
fn rebound_speed_follows_energy_loss() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    for v in [700.0, 1000.0, 2000.0, 5000.0] {
        let r = collide(&m, v, jkr_contact::engine::DEFAULT_DT_OVER_TC);
        assert_eq!(r.outcome, Outcome::Bounce);
        let expected = (v * v - c.v_stick_cm_s * c.v_stick_cm_s).sqrt();
        let rel = (r.v_rel_after_cm_s - expected) / expected;
        eprintln!(
            "v {v}: after {:.3}, expected {expected:.3}, rel {rel:.2e}, ledger err {:.2e}",
            r.v_rel_after_cm_s, r.relative_energy_error
        );
        assert!(
            rel.abs() < 0.01,
            "v = {v}: {} vs {expected}",
            r.v_rel_after_cm_s
        );
        // The breaking channel holds exactly one cycle loss.
        let rel_b = (r.ledger.dissipated_breaking_erg - c.e_cycle_erg) / c.e_cycle_erg;
        assert!(rel_b.abs() < 1e-9, "{rel_b}");
    }
}

/// Issue 2 §3: time-step convergence of the sticking threshold and of the ledger error.
/// Records the numbers used to choose DEFAULT_DT_OVER_TC (docs/validation.md).
#[test]
fn sticking_threshold_and_ledger_converge_with_dt() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let mut errs = Vec::new();
    for dt in [0.2, 0.1, 0.05, 0.02] {
        let v = sticking_threshold(&m, dt, 500.0, 700.0);
        let r = collide(&m, 1000.0, dt);
        let rel = (v - c.v_stick_cm_s) / c.v_stick_cm_s;
        eprintln!(
            "dt {dt} t_c: v_stick {v:.3} (rel {rel:.2e}), ledger err at 10 m/s {:.2e}",
            r.relative_energy_error
        );
        errs.push((rel.abs(), r.relative_energy_error));
    }
    // Converged to < 1 % at every dt <= 0.1 t_c and the ledger error shrinks with dt.
    assert!(errs[1].0 < 0.01 && errs[2].0 < 0.01 && errs[3].0 < 0.01);
    assert!(errs[3].1 < errs[1].1, "{errs:?}");
}

/// Issue 2 §3 extremes: head-on and glancing pairs from 1e-3 to 1e4 cm/s stay finite and keep
/// the ledger (relative error < 2e-2 of max(scale, E_break); measured worst 8.8e-3, ice at
/// 1e4 cm/s, where one step moves the monomers by more than delta_c).
#[test]
fn extreme_speeds_stay_finite_and_keep_the_ledger() {
    let mut worst: f64 = 0.0;
    for m in [Material::ice(), Material::silicate()] {
        for &v in &[1e-3, 1e-1, 10.0, 1e3, 1e4] {
            for &b in &[0.0, 1.0, 1.9] {
                let p = PairCollision {
                    impact_parameter_over_r0: b,
                    ..PairCollision::head_on(v)
                };
                let r = run_pair_collision(&m, p).unwrap();
                worst = worst.max(r.relative_energy_error);
                assert!(r.v_rel_after_cm_s.is_finite());
                assert!(r.ledger.total_erg().is_finite());
                assert!(
                    r.relative_energy_error < 2e-2,
                    "{} v {v} b {b}: {:e} {:?}",
                    m.name,
                    r.relative_energy_error,
                    r.outcome
                );
                assert_ne!(r.outcome, Outcome::Miss);
            }
        }
    }
    eprintln!("extremes: worst relative ledger error {worst:.2e}");
}

fn bonded_pair(m: &Material, dt_over_tc: f64, stretch_cm: f64) -> Engine {
    let c = m.constants().unwrap();
    let d = 2.0 * c.r0_cm - c.delta_0_cm + stretch_cm;
    Engine::new(
        m,
        State {
            positions_cm: vec![DVec3::ZERO, DVec3::new(d, 0.0, 0.0)],
            velocities_cm_s: vec![DVec3::ZERO; 2],
            angular_velocities_rad_s: vec![DVec3::ZERO; 2],
            contacts: vec![jkr_contact::ContactRecord::fresh(0, 1, [0; 3], DVec3::X)],
        },
        EngineConfig {
            dt_s: dt_over_tc * c.t_c_s,
            k_n: 0.0,
            boundary: Boundary::Open,
        },
    )
    .unwrap()
}

/// Issue 2 §3 extremes: a bonded pair at rest stays at rest for 1e6 steps (no drift).
/// At equilibrium the JKR force is zero to rounding (~1e-13 F_c), so the monomers may only
/// jiggle by ~1e-13 delta_0; we allow 1e-9 delta_0 and 1e-9 cm/s.
#[test]
fn bonded_pair_at_rest_stays_at_rest() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let mut e = bonded_pair(&m, jkr_contact::engine::DEFAULT_DT_OVER_TC, 0.0);
    let x0 = e.positions().to_vec();
    e.run(1_000_000);
    for (a, b) in e.positions().iter().zip(&x0) {
        assert!((*a - *b).length() < 1e-9 * c.delta_0_cm, "{a} vs {b}");
    }
    for v in e.velocities() {
        assert!(v.length() < 1e-9);
    }
    for w in e.angular_velocities() {
        assert_eq!(*w, DVec3::ZERO);
    }
    assert_eq!(e.contact_count(), 1);
    let l = e.ledger();
    assert_eq!(l.dissipated_erg(), 0.0);
}

/// docs/physics.md §6.1 / §1.8: small normal oscillation about delta_0 with angular frequency
/// sqrt(k_stiff / mu) (period ~6.3 t_c), and energy error < 1e-4 over 100 periods.
#[test]
fn normal_oscillation_period_and_energy() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let dt = jkr_contact::engine::DEFAULT_DT_OVER_TC;
    let mut e = bonded_pair(&m, dt, 1e-3 * c.delta_0_cm);
    let l0 = e.ledger();
    let mut crossings = Vec::new();
    let mut prev = e.positions()[1].x - e.positions()[0].x - (2.0 * c.r0_cm - c.delta_0_cm);
    let steps = (100.0 * 6.3 / dt) as u64;
    for k in 0..steps {
        e.step();
        let s = e.positions()[1].x - e.positions()[0].x - (2.0 * c.r0_cm - c.delta_0_cm);
        if prev > 0.0 && s <= 0.0 {
            crossings.push(k as f64 + prev / (prev - s));
        }
        prev = s;
    }
    let period_steps =
        (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let period_s = period_steps * dt * c.t_c_s;
    let mu = c.m0_g / 2.0;
    let expected = std::f64::consts::TAU * (mu / c.k_normal_dyn_cm).sqrt();
    let rel = (period_s - expected) / expected;
    eprintln!(
        "period {:.4} t_c, expected {:.4} t_c",
        period_s / c.t_c_s,
        expected / c.t_c_s
    );
    // 1e-3 delta_0 amplitude: anharmonic shift ~1e-3, Verlet phase error (w dt)^2/24 ~ 1e-4.
    assert!(rel.abs() < 3e-3, "{rel}");
    let err = e.ledger().relative_error_since(&l0);
    assert!(err < 1e-4, "{err}");
}

/// docs/physics.md §6.1: "With k_n > 0, v_stick goes up". 650 cm/s bounces undamped; with
/// k_n = 0.1 the damping work is booked and the threshold lies higher; the ledger balances
/// with the damping channel counted.
#[test]
fn damping_raises_the_sticking_threshold() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let undamped = collide(&m, 650.0, jkr_contact::engine::DEFAULT_DT_OVER_TC);
    assert_eq!(undamped.outcome, Outcome::Bounce);
    let damped = run_pair_collision(
        &m,
        PairCollision {
            k_n: 0.1,
            ..PairCollision::head_on(650.0)
        },
    )
    .unwrap();
    assert!(damped.ledger.dissipated_damping_erg > 0.0);
    assert!(
        damped.relative_energy_error < 1e-2,
        "{}",
        damped.relative_energy_error
    );
    if damped.outcome == Outcome::Bounce {
        assert!(damped.v_rel_after_cm_s < undamped.v_rel_after_cm_s);
    }
    // Bisection of the damped threshold.
    let (mut lo, mut hi) = (c.v_stick_cm_s * 0.9, c.v_stick_cm_s * 3.0);
    let outcome = |v: f64| {
        run_pair_collision(
            &m,
            PairCollision {
                k_n: 0.1,
                ..PairCollision::head_on(v)
            },
        )
        .unwrap()
        .outcome
    };
    assert_eq!(outcome(hi), Outcome::Bounce);
    while hi - lo > 1e-3 * hi {
        let mid = 0.5 * (lo + hi);
        if outcome(mid) == Outcome::Stick {
            lo = mid
        } else {
            hi = mid
        }
    }
    eprintln!(
        "damped (k_n = 0.1) sticking threshold {lo:.1} cm/s vs undamped {:.1}",
        c.v_stick_cm_s
    );
    assert!(lo > 1.02 * c.v_stick_cm_s);
}

/// Engine-level friction channels (docs/physics.md §1.4-1.6): a bonded pair spun in the three
/// relative modes. Counter-rotation about an axis normal to the bond is pure rolling
/// (n_i + n_j grows, n_i - n_j stays along e), co-rotation is sliding (n_i + n_j stays 0),
/// counter-spin about the bond is twisting. The other channels get < 1 % of the mode's
/// dissipation and the ledger balances (< 2e-3). Counter-rotation and counter-spin carry no
/// angular momentum, so more than half the spin energy must be dissipated; co-rotation
/// carries 2 I0 w, which the sliding spring hands to the orbit of the pair, so only a part
/// (measured 23 %) can be dissipated there.
#[test]
fn spin_modes_dissipate_in_their_own_channel() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    // 3e7 rad/s: spin energy I0 w^2 = 1.5e-10 erg, surface speed w r0 = 300 cm/s, so each
    // step moves the springs by ~0.07 of their critical stretch.
    let w = 3e7;
    let z = DVec3::Z;
    let x = DVec3::X;
    for (name, w_i, w_j, min_fraction) in [
        ("rolling", w * z, -w * z, 0.5),
        ("sliding", w * z, w * z, 0.1),
        ("twisting", w * x, -w * x, 0.5),
    ] {
        let d = 2.0 * c.r0_cm - c.delta_0_cm;
        let mut e = Engine::new(
            &m,
            State {
                positions_cm: vec![DVec3::ZERO, DVec3::new(d, 0.0, 0.0)],
                velocities_cm_s: vec![DVec3::ZERO; 2],
                angular_velocities_rad_s: vec![w_i, w_j],
                contacts: vec![jkr_contact::ContactRecord::fresh(0, 1, [0; 3], DVec3::X)],
            },
            EngineConfig::with_default_dt(&c, 0.0, Boundary::Open),
        )
        .unwrap();
        let l0 = e.ledger();
        e.run(200_000);
        let l = e.ledger();
        let (own, others) = match name {
            "rolling" => (
                l.dissipated_rolling_erg,
                l.dissipated_sliding_erg + l.dissipated_twisting_erg,
            ),
            "sliding" => (
                l.dissipated_sliding_erg,
                l.dissipated_rolling_erg + l.dissipated_twisting_erg,
            ),
            _ => (
                l.dissipated_twisting_erg,
                l.dissipated_rolling_erg + l.dissipated_sliding_erg,
            ),
        };
        let spin = l0.kinetic_rotation_erg;
        eprintln!("{name}: own {own:.3e} erg of spin {spin:.3e}, others {others:.1e}, ledger {:.1e}, contacts {}", l.relative_error_since(&l0), e.contact_count());
        assert!(own > min_fraction * spin, "{name}: {own} of {spin}");
        assert!(others < 0.01 * own, "{name}: others {others} vs {own}");
        // Measured 1.8e-6 (rolling), 8.1e-4 (sliding: stiffest spring), 1.5e-5 (twisting).
        assert!(l.relative_error_since(&l0) < 2e-3);
    }
}
