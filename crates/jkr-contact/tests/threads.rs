//! Determinism across thread counts (issue 19 §2): the same run on 1, 2, 3, 4, 8 and 16
//! rayon threads ends in bit-identical positions, velocities, spins, contacts and ledger, on
//! systems large enough for every parallel path (docs/architecture.md "Determinism"). Each
//! test asserts through `Engine::path_counts` that the paths it names were taken: the
//! parallel neighbour search (from 4096 monomers) and, on one thread, the pipelined pass's
//! load ring (from 65 536 pairs; lowered here with `set_ring_min_pairs` so that a 9000-monomer
//! system takes it).
//!
//! Exact equality is the expected value, not a tolerance: every per-monomer sum runs in a
//! fixed order over the CSR contact list and every scalar reduction over fixed chunks, so
//! how a pass is cut into pieces (two-ended on 2 threads, halving otherwise, serial or
//! pipelined on 1) changes which thread does an operation, never its operands or order.
//! Oversubscribing the cores (8 and 16 threads on 2) only changes the interleaving.

use glam::DVec3;
use jkr_contact::engine::{BoxMotion, PathCounts};
use jkr_contact::synthetic::{lattice_gas, random_aggregate};
use jkr_contact::{Boundary, ContactRecord, EnergyLedger, Engine, EngineConfig, Material, State};
use rand::{RngExt, SeedableRng};

/// The thread counts of issue 19 §2.
const THREADS: [usize; 6] = [1, 2, 3, 4, 8, 16];

/// Systems at least this large take the parallel neighbour search (4096 monomers,
/// `engine/neighbors.rs`) and the parallel monomer passes (2048, `engine/parallel.rs`).
const PAR_SEARCH_MONOMERS: usize = 4096;
/// Pair lists at least this long take the parallel pair pass (`engine/parallel.rs`).
const PAR_PAIRS: usize = 2048;

/// Everything a run leaves behind that the determinism claim covers.
#[derive(Debug, PartialEq)]
struct Final {
    positions: Vec<DVec3>,
    velocities: Vec<DVec3>,
    spins: Vec<DVec3>,
    contacts: Vec<ContactRecord>,
    ledger: EnergyLedger,
    virial: Option<f64>,
    rebuilds: u64,
    /// Which paths the run took: not compared (the ring is a one-thread path).
    paths: PathCounts,
}

impl Final {
    fn of(e: &Engine) -> Self {
        Self {
            positions: e.positions().to_vec(),
            velocities: e.velocities().to_vec(),
            spins: e.angular_velocities().to_vec(),
            contacts: e.contacts(),
            ledger: e.ledger(),
            virial: e.virial_pressure_dyn_cm2(),
            rebuilds: e.pair_list_rebuilds(),
            paths: e.path_counts(),
        }
    }
}

/// Runs `run` on a fresh rayon pool of each of [`THREADS`] and asserts that every final
/// state equals the one-thread state bit for bit and that every run with more than one
/// thread searched its neighbours in parallel; returns the one-thread state for path checks.
fn same_at_every_thread_count(run: impl Fn() -> Final + Sync) -> Final {
    let mut states = THREADS.iter().map(|&t| {
        let s = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(&run);
        (t, s)
    });
    let (_, first) = states.next().unwrap();
    for (t, s) in states {
        assert!(
            s.positions == first.positions,
            "{t} threads: positions differ"
        );
        assert!(
            s.velocities == first.velocities,
            "{t} threads: velocities differ"
        );
        assert!(s.spins == first.spins, "{t} threads: spins differ");
        assert!(s.contacts == first.contacts, "{t} threads: contacts differ");
        assert_eq!(s.ledger, first.ledger, "{t} threads: ledger differs");
        assert_eq!(s.virial, first.virial, "{t} threads: virial differs");
        assert_eq!(s.rebuilds, first.rebuilds, "{t} threads: rebuilds differ");
        // Every rebuild (the initial one included) of a >= 4096-monomer system searches in
        // parallel blocks; with several threads the pass is never the pipelined one.
        assert_eq!(s.paths.parallel_searches, s.rebuilds, "{t} threads");
        assert_eq!(
            s.paths.ring_passes, 0,
            "{t} threads: ring pass on several threads"
        );
    }
    assert_eq!(first.paths.parallel_searches, first.rebuilds);
    first
}

fn spins(n: usize, seed: u64, w_rad_s: f64) -> Vec<DVec3> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * w_rad_s
        })
        .collect()
}

/// A spinning random aggregate of `n` ice monomers in open space, `steps` steps; with
/// `ring`, every pair list gets a load ring (`set_ring_min_pairs(0)`) and the walk branches
/// rarely (1 %), so that contact partners are close in index and the ring is less than half
/// the pair list (`ring.rs`, `ring_layout`).
fn open_run(n: usize, k_n: f64, steps: u64, ring: bool) -> Final {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let branch = if ring { 0.01 } else { 0.3 };
    let (pos, vel) = random_aggregate(&m, n, 7, branch, 400.0).unwrap();
    let w = spins(n, 8, 400.0 / c.r0_cm);
    let mut e = Engine::new(
        &m,
        State {
            positions_cm: pos,
            velocities_cm_s: vel,
            angular_velocities_rad_s: w,
            contacts: vec![],
        },
        EngineConfig::with_default_dt(&c, k_n, Boundary::Open),
    )
    .unwrap();
    if ring {
        e.set_ring_min_pairs(0);
    }
    assert!(e.len() >= PAR_SEARCH_MONOMERS);
    assert!(e.pair_list_len() >= PAR_PAIRS, "{}", e.pair_list_len());
    e.run(steps);
    Final::of(&e)
}

/// Open space without damping: `run` fuses each second half kick with the next first one;
/// on one thread it takes the pipelined pair-and-kick pass, on more the parallel pair pass,
/// the parallel fused kicks and (in rebuilds) the parallel neighbour search.
#[test]
fn open_undamped_any_thread_count_is_bit_identical() {
    let f = same_at_every_thread_count(|| open_run(5000, 0.0, 150, false));
    assert!(f.rebuilds > 1, "no pair-list rebuild within the run");
    assert!(f.contacts.len() > 1000);
    // 5000 monomers have fewer than 65 536 pairs: the one-thread pass without the ring.
    assert!(f.paths.ring_passes == 0 && f.rebuilds > 1);
}

/// The same with the load ring on one thread (every pipelined pass but each `run` call's
/// last writes the loads into the ring, far pairs to the whole array too), against the
/// parallel pair pass on 2 to 16 threads.
#[test]
fn open_undamped_ring_any_thread_count_is_bit_identical() {
    let steps = 150;
    let f = same_at_every_thread_count(|| open_run(9000, 0.0, steps, true));
    assert!(f.rebuilds > 1, "no pair-list rebuild within the run");
    // One `run` call: all passes but the last use the ring.
    assert_eq!(f.paths.ring_passes, steps - 1);
    assert!(f.ledger.dissipated_breaking_erg > 0.0, "no contact broke");
}

/// Open space with damping (k_n > 0): separate half-kick passes with the damping work summed
/// in fixed chunks between them, the non-pipelined path on every thread count.
#[test]
fn open_damped_any_thread_count_is_bit_identical() {
    let f = same_at_every_thread_count(|| open_run(5000, 0.1, 100, false));
    assert!(f.rebuilds > 1, "no pair-list rebuild within the run");
    assert!(f.ledger.dissipated_damping_erg != 0.0);
}

/// A damped (k_n = 0.1) compression of a 16^3 silicate `lattice_gas` (4096 monomers): the box
/// shrinks at 2000 cm/s with `motion`, through wraps, contacts across faces, boundary work and
/// pair-list rebuilds.
fn periodic_run(motion: BoxMotion) -> Final {
    let m = Material::silicate();
    let c = m.constants().unwrap();
    let (pos, vel, l) = lattice_gas(&m, 16, 4, 300.0).unwrap();
    let n = pos.len();
    let cfg = EngineConfig::with_default_dt(&c, 0.1, Boundary::Periodic { side_cm: l });
    let mut e = Engine::new(
        &m,
        State {
            positions_cm: pos,
            velocities_cm_s: vel,
            angular_velocities_rad_s: vec![DVec3::ZERO; n],
            contacts: vec![],
        },
        cfg,
    )
    .unwrap();
    e.set_box_motion(motion).unwrap();
    e.set_box_side(l, -2000.0).unwrap();
    assert!(e.len() >= PAR_SEARCH_MONOMERS);
    assert!(e.pair_list_len() >= PAR_PAIRS, "{}", e.pair_list_len());
    e.run(200);
    Final::of(&e)
}

fn periodic_any_thread_count_is_bit_identical(motion: BoxMotion) {
    let f = same_at_every_thread_count(|| periodic_run(motion));
    assert!(f.rebuilds > 1, "no pair-list rebuild within the run");
    assert!(
        f.contacts.iter().any(|r| r.shift != [0; 3]),
        "no contact through a face"
    );
    assert!(f.ledger.boundary_work_erg != 0.0);
    assert!(f.ledger.dissipated_damping_erg != 0.0);
}

/// Shrinking periodic box, moving images (docs/physics.md §3.1 option A): the periodic
/// neighbour search in parallel, the boundary-work sum and the virial in fixed chunks.
#[test]
fn periodic_moving_images_any_thread_count_is_bit_identical() {
    periodic_any_thread_count_is_bit_identical(BoxMotion::MovingImages);
}

/// Shrinking periodic box, affine remap (docs/physics.md §3.1 option B): the same paths plus
/// the per-step position rescale.
#[test]
fn periodic_affine_any_thread_count_is_bit_identical() {
    periodic_any_thread_count_is_bit_identical(BoxMotion::Affine);
}
