//! The validated configuration a sweep runs on, and its hash (what ties a results folder to
//! the configuration that produced it).

use jkr_contact::Material;
use serde::{Deserialize, Serialize};

/// How pebbles are prepared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PebbleConfig {
    /// Monomers in the BCCA cell (a power of two; the paper uses 16384).
    pub cell_monomers: usize,
    /// Also build eight-cell pebbles (2x2x2 tiling, then carving), as the paper's larger runs.
    pub eight_cell: bool,
    /// Dimensionless compression rate C_v = -(dL/dt) t_c / L.
    pub compression_strain_rate: f64,
    /// Compress to each phi_s in turn from the previous one (one pass to the largest phi_s)
    /// instead of from the BCCA each time.
    pub chain_compression: bool,
    /// Time step of compression and relaxation (fraction of t_c); `None`: aggregate-gen's
    /// default.
    pub dt_over_tc: Option<f64>,
    /// Cap on the steps of each relaxation (after compression, after carving); `None`:
    /// aggregate-gen's default.
    pub relax_max_steps: Option<u64>,
    /// Relaxation ends when E_kin / N < this x E_roll; `None`: aggregate-gen's default.
    pub relax_kinetic_tolerance: Option<f64>,
    /// How the compression box moves the monomers (`affine`, aggregate-gen's default, or
    /// `moving_images`); part of the config hash, so a sweep is never resumed with the other.
    pub compression_box_motion: aggregate_gen::BoxMotion,
    /// Independent BCCA cells per material (each gives its own pebbles; every grid point runs
    /// on each). Left out of the hash at 1, so configs from before the key hash as they did.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub realizations: u32,
}

/// Most realizations per material: a bound on a request's cost (each is a full BCCA chain).
pub const MAX_REALIZATIONS: u32 = 1000;

fn one() -> u32 {
    1
}

fn is_one(k: &u32) -> bool {
    *k == 1
}

/// How each collision is run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionConfig {
    /// Time step as a fraction of the material's t_c.
    pub dt_over_tc: f64,
    /// Normal damping coefficient during collisions (the paper uses 0).
    pub k_n: f64,
    /// Random relative orientations per (material, phi_s, pebble, v0).
    pub orientations: u32,
    /// Hard cap on steps per collision (the stopping rule usually ends it earlier).
    pub max_steps: u64,
    /// Initial gap between the closest monomers of the two pebbles (r0); `None`: collision-sim's
    /// default. Likewise for the stopping-rule keys below (docs/collisions.md describes them).
    pub gap_over_r0: Option<f64>,
    /// Sampling interval of the stopping rule and the connection series (t_c).
    pub check_every_tc: Option<f64>,
    /// How long "stuck and settled" must hold before stopping (t_c).
    pub settle_window_tc: Option<f64>,
    /// Relative centre-of-mass speed below which the pair counts as settled (fraction of v0).
    pub settle_v_rel_frac: Option<f64>,
    /// 0: the contact set must be unchanged over the window; n > 0: contact count may drift by n.
    pub contact_change_tol: Option<u64>,
    /// How long "separated" must hold before stopping (t_c).
    pub separation_window_tc: Option<f64>,
}

/// One material's part of the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaterialGrid {
    /// The spec as written (`ice`, `silicate` or a material JSON path).
    pub spec: String,
    /// The resolved material parameters (what the hash covers).
    pub material: Material,
    /// Initial filling factors, ascending.
    pub phi_s: Vec<f64>,
    /// Collision velocities v0 (cm/s), ascending.
    pub v0_cm_s: Vec<f64>,
    /// This material's compression rate C_v, overriding `pebbles.compression_strain_rate`
    /// (weakly sticky silicate needs a slower box than ice).
    pub compression_strain_rate: Option<f64>,
}

impl MaterialGrid {
    /// The pebble settings for this material (its own compression rate, if any).
    pub fn pebble_config(&self, base: &PebbleConfig) -> PebbleConfig {
        let mut p = base.clone();
        if let Some(r) = self.compression_strain_rate {
            p.compression_strain_rate = r;
        }
        p
    }
}

/// Which points enter the fits (analysis only: not part of the config hash).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitConfig {
    /// Material names whose points enter the fits of C, C_con and C_2 (the paper fits ice).
    pub materials: Vec<String>,
    /// Fiducial (one-cell) pebbles enter the fit only at v0 >= this (cm/s); the paper uses 200
    /// because slow collisions of small pebbles have about one contact point. Eight-cell
    /// pebbles always enter.
    pub fiducial_v0_min_cm_s: f64,
    /// Bracket [min, max] for C.
    pub c_range: [f64; 2],
    /// Bracket [min, max] for C_con.
    pub c_con_range: [f64; 2],
    /// Bracket [min, max] for C_2.
    pub c2_range: [f64; 2],
}

/// A validated sweep configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepConfig {
    /// Label used in the report.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Master seed: every random stream derives from it and from the identity of what it seeds.
    pub master_seed: u64,
    /// Pebble preparation.
    pub pebbles: PebbleConfig,
    /// Collisions.
    pub collision: CollisionConfig,
    /// Grid per material.
    pub materials: Vec<MaterialGrid>,
    /// Fitting.
    pub fit: FitConfig,
}

impl SweepConfig {
    /// Hash of everything that changes the simulated numbers (not the name, the description or
    /// the fit settings, which only change the analysis): a results folder made under one hash
    /// must not be mixed with points of another.
    pub fn numbers_hash(&self) -> String {
        #[derive(Serialize)]
        struct Numbers<'a> {
            master_seed: u64,
            pebbles: &'a PebbleConfig,
            collision: &'a CollisionConfig,
            materials: Vec<(&'a Material, Option<f64>)>,
        }
        let n = Numbers {
            master_seed: self.master_seed,
            pebbles: &self.pebbles,
            collision: &self.collision,
            materials: self
                .materials
                .iter()
                .map(|m| (&m.material, m.compression_strain_rate))
                .collect(),
        };
        // The grid lists are left out on purpose: adding a v0 to a finished sweep only adds
        // points, and every point is keyed by its own identity.
        let text = serde_json::to_string(&n).unwrap_or_default();
        format!("{:016x}", fnv1a64(text.as_bytes()))
    }
}

/// FNV-1a, 64 bit: a stable hash (std's hashers may change between Rust releases).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
