//! Bit-identity of `run` against single steps, on one and two threads, in open space, with
//! the pipelined pass's ring, and in a shrinking periodic box.

use glam::DVec3;
use rand::{RngExt, SeedableRng};

use super::{Boundary, BoxMotion, ContactRecord, Engine, EngineConfig};
use crate::{EnergyLedger, Material};

/// Everything a run leaves behind, for bit-wise comparisons.
type Snapshot = (
    Vec<DVec3>,
    Vec<DVec3>,
    Vec<DVec3>,
    Vec<ContactRecord>,
    EnergyLedger,
    Option<f64>,
    u64,
);

fn snapshot(e: &Engine) -> Snapshot {
    (
        e.positions().to_vec(),
        e.velocities().to_vec(),
        e.angular_velocities().to_vec(),
        e.contacts(),
        e.ledger(),
        e.virial_pressure_dyn_cm2(),
        e.pair_list_rebuilds(),
    )
}

/// `make` builds the engine; it is advanced by `steps` with `run` in pieces and with
/// single `step` calls, on 1 and 2 threads: all four must agree bit for bit.
fn run_matches_steps(make: &(dyn Fn() -> Engine + Sync), steps: u64) -> Snapshot {
    let go = |threads: usize, by_step: bool| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut e = make();
            if by_step {
                for _ in 0..steps {
                    e.step();
                }
            } else {
                // Uneven pieces (a single step too) so that the pass boundaries move.
                let mut left = steps;
                for piece in [1, 7, 64].iter().cycle() {
                    let k = (*piece).min(left);
                    e.run(k);
                    left -= k;
                    if left == 0 {
                        break;
                    }
                }
            }
            snapshot(&e)
        })
    };
    let a = go(1, true);
    for (threads, by_step) in [(1, false), (2, false), (2, true)] {
        let b = go(threads, by_step);
        assert!(a.0 == b.0 && a.1 == b.1 && a.2 == b.2, "state differs");
        assert!(a.3 == b.3, "contacts differ");
        assert_eq!(a.4, b.4);
        assert_eq!(a.5, b.5);
        assert_eq!(a.6, b.6);
    }
    a
}

/// Without damping `run` fuses each second half kick with the next first half kick:
/// bit-identical to single steps, in open space (3000 monomers: parallel paths).
#[test]
fn fused_run_matches_single_steps_open() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let make = || {
        let (pos, vel) = crate::synthetic::random_aggregate(&m, 3000, 5, 0.3, 300.0).unwrap();
        let n = pos.len();
        let w = vec![DVec3::new(1.0, -2.0, 0.5) * (300.0 / c.r0_cm); n];
        let cfg = EngineConfig::with_default_dt(&c, 0.0, Boundary::Open);
        Engine::from_parts(&m, pos, vel, w, vec![], cfg).unwrap()
    };
    let a = run_matches_steps(&make, 300);
    assert!(a.6 > 1, "no rebuild during the run");
}

/// The pipelined pass's load ring: on 9000 monomers (five blocks) the ring covers all but
/// the far pairs (the random walk's branches join monomers far apart in index), contacts
/// break and form under 600 cm/s rms, and `run` (the ring, the far pairs' copies, the
/// breaking contacts' saved loads, the whole array in the last step of each call) stays
/// bit-identical to single steps and to two threads (the whole array throughout).
#[test]
fn pipelined_ring_matches_single_steps() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    // Drift bounds: the default, zero (the kicks save every contact), huge (the pass
    // marks every contact).
    for factor in [2.0, 0.0, 1e12] {
        let make = || {
            let (pos, vel) = crate::synthetic::random_aggregate(&m, 9000, 8, 0.01, 600.0).unwrap();
            let n = pos.len();
            let w = vec![DVec3::new(-0.5, 1.0, 2.0) * (300.0 / c.r0_cm); n];
            let cfg = EngineConfig::with_default_dt(&c, 0.0, Boundary::Open);
            let mut e = Engine::from_parts(&m, pos, vel, w, vec![], cfg).unwrap();
            // The ring from the first rebuild on (the pair list is the same either way).
            e.pipe.ring_min_pairs = 0;
            e.pipe.drift_bound_factor = factor;
            e.rebuild_pair_list();
            e
        };
        let e = make();
        assert!(!e.pipe.ring.is_empty() && e.pipe.ring.len() < e.list.pairs.len() / 2);
        assert!(!e.pipe.far_pairs.is_empty());
        let a = run_matches_steps(&make, 200);
        assert!(a.4.dissipated_breaking_erg > 0.0, "no contact broke");
    }
}

/// The same in a shrinking periodic box (wraps, image contacts, boundary work), for both
/// box motions.
#[test]
fn fused_run_matches_single_steps_periodic() {
    let m = Material::silicate();
    let c = m.constants().unwrap();
    for motion in [BoxMotion::MovingImages, BoxMotion::Affine] {
        let make = || {
            let k = 14;
            let a = 2.05 * c.r0_cm;
            let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
            let mut u = || rng.random_range(-1.0..1.0);
            let (mut pos, mut vel) = (Vec::new(), Vec::new());
            for i in 0..k {
                for j in 0..k {
                    for l in 0..k {
                        let jit = DVec3::new(u(), u(), u()) * 0.02 * c.r0_cm;
                        pos.push((DVec3::new(i as f64, j as f64, l as f64) + 0.5) * a + jit);
                        vel.push(DVec3::new(u(), u(), u()) * 300.0);
                    }
                }
            }
            let side = k as f64 * a;
            let n = pos.len();
            let cfg = EngineConfig::with_default_dt(&c, 0.0, Boundary::Periodic { side_cm: side });
            let mut e =
                Engine::from_parts(&m, pos, vel, vec![DVec3::ZERO; n], vec![], cfg).unwrap();
            e.set_box_motion(motion).unwrap();
            e.set_box_side(side, -2000.0).unwrap();
            e
        };
        let a = run_matches_steps(&make, 300);
        assert!(a.3.iter().any(|r| r.shift != [0; 3]), "no image contact");
        assert!(a.4.boundary_work_erg != 0.0);
    }
}
