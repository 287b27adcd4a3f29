//! The grid: which pebbles are prepared and which collisions are run, each with a stable
//! identity, a seed derived from that identity, and its shard.
//!
//! Seeds come from the master seed and the *name* of what they seed (never from an index in
//! a loop), so that adding a v0, running points in another order, on another thread count or in
//! another shard gives every point the same seed.

use std::fmt;

use jkr_contact::Material;
use rand::Rng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::config::{fnv1a64, SweepConfig};

/// Fiducial (one cell) or eight-cell pebble.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PebbleKind {
    /// Carved from one compressed cell.
    Fiducial,
    /// Carved from 2x2x2 merged copies of the cell.
    EightCell,
}

impl PebbleKind {
    /// Short tag used in folder names and tables.
    pub fn tag(self) -> &'static str {
        match self {
            Self::Fiducial => "fid",
            Self::EightCell => "eight",
        }
    }
}

/// One prepared pebble: material, phi_s and kind.
#[derive(Debug, Clone, PartialEq)]
pub struct PebbleKey {
    /// Index into the config's material list.
    pub material_index: usize,
    /// Material name.
    pub material: String,
    /// Initial filling factor.
    pub phi_s: f64,
    /// Fiducial or eight-cell.
    pub kind: PebbleKind,
    /// Which independent BCCA cell it comes from (0-based; `pebbles.realizations`).
    pub realization: u32,
}

impl PebbleKey {
    /// Folder name under `pebbles/`, e.g. `ice_phi0.1_fid`, and `ice_phi0.1_fid_r1` for
    /// realization 1 (realization 0 keeps the name of sweeps from before realizations).
    pub fn id(&self) -> String {
        format!(
            "{}_phi{}_{}{}",
            self.material,
            self.phi_s,
            self.kind.tag(),
            realization_suffix(self.realization)
        )
    }
}

/// `""` for realization 0, `"_r{k}"` otherwise: appended to the ids (and seed identities) of
/// a realization's units, so realization 0 is exactly the sweep without realizations.
pub fn realization_suffix(realization: u32) -> String {
    if realization == 0 {
        String::new()
    } else {
        format!("_r{realization}")
    }
}

/// One collision: a pebble, a velocity and an orientation draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The pebble (both colliders are copies of it).
    pub pebble: PebbleKey,
    /// Relative collision velocity (cm/s).
    pub v0_cm_s: f64,
    /// Which orientation draw (0-based).
    pub orientation: u32,
    /// The seed of this collision's random rotation, from the master seed and [`Point::id`].
    pub seed: u64,
}

impl Point {
    /// Folder name under `points/`, e.g. `ice_phi0.1_fid_v200_o0`.
    pub fn id(&self) -> String {
        format!(
            "{}_v{}_o{}",
            self.pebble.id(),
            self.v0_cm_s,
            self.orientation
        )
    }
}

/// The K-th (1-based) of N slices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based index.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Whether the `index`-th item (0-based, in id order) belongs to this shard.
    pub fn owns(self, index: usize) -> bool {
        index % self.n == self.k - 1
    }

    /// A tag for file names (`all` or `3of8`).
    pub fn tag(self) -> String {
        if self.n == 1 {
            "all".into()
        } else {
            format!("{}of{}", self.k, self.n)
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// `--shard K/N` parse error.
#[derive(Debug, thiserror::Error)]
#[error("--shard '{0}': expected K/N with 1 <= K <= N, e.g. --shard 2/8")]
pub struct ShardParseError(String);

impl std::str::FromStr for Shard {
    type Err = ShardParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || ShardParseError(s.to_string());
        let (k, n) = s.split_once('/').ok_or_else(err)?;
        let k: usize = k.trim().parse().map_err(|_| err())?;
        let n: usize = n.trim().parse().map_err(|_| err())?;
        if k == 0 || n == 0 || k > n {
            return Err(err());
        }
        Ok(Shard { k, n })
    }
}

/// A seed for the thing named `identity`: Pcg64 with the master seed as state and the
/// identity's stable hash as stream, so different identities get independent streams.
pub fn derive_seed(master_seed: u64, identity: &str) -> u64 {
    let stream = u128::from(fnv1a64(identity.as_bytes()));
    let mut rng = Pcg64::new(u128::from(master_seed), stream);
    rng.next_u64()
}

/// Everything the sweep will compute, in a fixed (id) order.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Every pebble some point needs.
    pub pebbles: Vec<PebbleKey>,
    /// Every collision, sorted by id.
    pub points: Vec<Point>,
}

impl Grid {
    /// Expands the config.
    pub fn new(cfg: &SweepConfig) -> Self {
        let mut kinds = vec![PebbleKind::Fiducial];
        if cfg.pebbles.eight_cell {
            kinds.push(PebbleKind::EightCell);
        }
        let mut pebbles = Vec::new();
        let mut points = Vec::new();
        let keys = cfg.materials.iter().enumerate().flat_map(|(mi, m)| {
            let kinds = &kinds;
            (0..cfg.pebbles.realizations).flat_map(move |realization| {
                m.phi_s.iter().flat_map(move |&phi_s| {
                    kinds.iter().map(move |&kind| PebbleKey {
                        material_index: mi,
                        material: m.material.name.clone(),
                        phi_s,
                        kind,
                        realization,
                    })
                })
            })
        });
        for key in keys {
            let m = &cfg.materials[key.material_index];
            for &v0_cm_s in &m.v0_cm_s {
                for orientation in 0..cfg.collision.orientations {
                    let mut p = Point {
                        pebble: key.clone(),
                        v0_cm_s,
                        orientation,
                        seed: 0,
                    };
                    p.seed = derive_seed(cfg.master_seed, &format!("collision/{}", p.id()));
                    points.push(p);
                }
            }
            pebbles.push(key);
        }
        points.sort_by_key(Point::id);
        Self { pebbles, points }
    }

    /// The points of one shard (round robin over the id order, which interleaves cheap and
    /// expensive velocities).
    pub fn shard_points(&self, shard: Shard) -> Vec<&Point> {
        self.points
            .iter()
            .enumerate()
            .filter(|(i, _)| shard.owns(*i))
            .map(|(_, p)| p)
            .collect()
    }

    /// Monomers in the largest pebble of the grid, estimated from the cell size ((pi/6) N for
    /// a fiducial pebble, 8 (pi/6) N * ... for an eight-cell one), for cost estimates.
    pub fn estimated_pebble_monomers(cell_monomers: usize, kind: PebbleKind) -> f64 {
        let fid = std::f64::consts::PI / 6.0 * cell_monomers as f64;
        match kind {
            PebbleKind::Fiducial => fid,
            // The sphere of radius L in a 2L cube: (pi/6) of 8 cells.
            PebbleKind::EightCell => 8.0 * fid,
        }
    }
}

/// The seed of a material's BCCA: one per (cell size, material, realization), independent of
/// the grid: identity `bcca/<material>/<cell_monomers>`, with `_r<k>` appended for k >= 1.
pub fn bcca_seed(
    master_seed: u64,
    material: &Material,
    cell_monomers: usize,
    realization: u32,
) -> u64 {
    derive_seed(
        master_seed,
        &format!(
            "bcca/{}/{}{}",
            material.name,
            cell_monomers,
            realization_suffix(realization)
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::super::config::ConfigSource;
    use super::*;

    #[test]
    fn shards_partition_the_grid() {
        let cfg = ConfigSource::locate("paper").unwrap().parse().unwrap();
        let grid = Grid::new(&cfg);
        assert_eq!(grid.points.len(), 2 * 4 * 2 * 6);
        let n = 7;
        let mut seen: Vec<String> = (1..=n)
            .flat_map(|k| grid.shard_points(Shard { k, n }))
            .map(Point::id)
            .collect();
        seen.sort();
        let all: Vec<String> = grid.points.iter().map(Point::id).collect();
        assert_eq!(seen, all);
    }

    #[test]
    fn seeds_depend_on_identity_not_order() {
        let cfg = ConfigSource::locate("quick").unwrap().parse().unwrap();
        let a = Grid::new(&cfg);
        let mut cfg2 = cfg.clone();
        cfg2.materials.reverse();
        cfg2.materials[0].v0_cm_s.insert(0, 1.0);
        let b = Grid::new(&cfg2);
        for p in &a.points {
            let q = b.points.iter().find(|q| q.id() == p.id()).unwrap();
            assert_eq!(p.seed, q.seed);
        }
        let mut seeds: Vec<u64> = a.points.iter().map(|p| p.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(seeds.len(), a.points.len());
    }

    #[test]
    fn shard_parsing() {
        assert_eq!("2/8".parse::<Shard>().unwrap(), Shard { k: 2, n: 8 });
        assert!("0/8".parse::<Shard>().is_err());
        assert!("9/8".parse::<Shard>().is_err());
        assert!("x".parse::<Shard>().is_err());
    }
}
