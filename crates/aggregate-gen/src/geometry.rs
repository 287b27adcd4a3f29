//! Geometric checks every aggregate passes on read, write and import (issue 21 §3): at least
//! one monomer, coordinates small enough for f64 to resolve a contact, no monomers overlapping
//! deeper than the engine accepts (`jkr_contact::engine::MAX_INITIAL_OVERLAP_OVER_DELTA0`).

use std::collections::HashMap;

use glam::DVec3;
use jkr_contact::engine::MAX_INITIAL_OVERLAP_OVER_DELTA0;
use jkr_contact::Material;

use crate::error::{AggregateError, Result};

/// Largest accepted |coordinate| and box side, in r0: at 1e6 r0 an f64 still resolves
/// 1e-10 r0, far below the equilibrium overlap delta_0 (~1e-2 r0), and squared distances
/// of any derived value (radius of gyration, box volume) stay finite.
pub const MAX_COORDINATE_OVER_R0: f64 = 1e6;

/// At least one monomer, every coordinate within [`MAX_COORDINATE_OVER_R0`] r0 of the origin.
pub(crate) fn check_extent(positions: &[DVec3], material: &Material) -> Result<()> {
    if positions.is_empty() {
        return Err(AggregateError::invalid(
            "0 monomers: allowed at least 1 monomer",
        ));
    }
    let max = MAX_COORDINATE_OVER_R0 * material.r0_cm;
    if let Some((k, x)) = positions
        .iter()
        .enumerate()
        .find(|(_, x)| x.abs().max_element() > max)
    {
        return Err(AggregateError::invalid(format!(
            "positions_cm[{k}] = [{:e}, {:e}, {:e}]: allowed |coordinate| <= {max:e} cm \
             ({MAX_COORDINATE_OVER_R0:e} r0)",
            x.x, x.y, x.z
        )));
    }
    Ok(())
}

/// No two monomers closer than 2 r0 - 20 delta_0 (minimum image in a periodic box): the engine
/// refuses such overlaps, and coincident monomers have no contact normal. Stops at the first.
pub(crate) fn check_overlaps(
    positions: &[DVec3],
    box_side_cm: Option<f64>,
    material: &Material,
) -> Result<()> {
    let c = material.constants()?;
    let max_delta = MAX_INITIAL_OVERLAP_OVER_DELTA0 * c.delta_0_cm;
    let min_d = 2.0 * c.r0_cm - max_delta;
    let hit = match box_side_cm {
        Some(l) if (l / min_d).floor() < 3.0 => brute_force(positions, l, min_d),
        _ => grid_search(positions, box_side_cm, min_d),
    };
    match hit {
        None => Ok(()),
        Some((i, j, d)) => Err(AggregateError::invalid(format!(
            "monomers {i} and {j} are {d:e} cm apart, overlapping by delta = {:e} cm: allowed \
             delta <= {max_delta:e} cm ({MAX_INITIAL_OVERLAP_OVER_DELTA0} delta_0)",
            2.0 * c.r0_cm - d
        ))),
    }
}

/// Distance of `a` and `b`, by minimum image when `l` is given (as `neighbors::min_image`,
/// not imported: neighbors depends on format, which depends on this file).
fn distance(a: DVec3, b: DVec3, l: Option<f64>) -> f64 {
    let d = b - a;
    match l {
        Some(l) => (d - (d / l).round() * l).length(),
        None => d.length(),
    }
}

/// Every pair (boxes under three cells of `min_d`): few monomers fit without an overlap, and
/// the search ends at the first one.
fn brute_force(positions: &[DVec3], l: f64, min_d: f64) -> Option<(usize, usize, f64)> {
    for j in 0..positions.len() {
        for i in 0..j {
            let d = distance(positions[i], positions[j], Some(l));
            if d < min_d {
                return Some((i, j, d));
            }
        }
    }
    None
}

/// Cells of side >= `min_d`, monomers inserted one by one and compared with the earlier ones
/// in the 27 cells around: linear for valid input, early exit for a pile of duplicates.
fn grid_search(
    positions: &[DVec3],
    box_side_cm: Option<f64>,
    min_d: f64,
) -> Option<(usize, usize, f64)> {
    let (side, ncell) = match box_side_cm {
        Some(l) => {
            let n = (l / min_d).floor() as i64;
            (l / n as f64, Some(n))
        }
        None => (min_d, None),
    };
    let wrap = |c: i64| ncell.map_or(c, |n| c.rem_euclid(n));
    let key = |x: DVec3| {
        let c = (x / side).floor();
        [wrap(c.x as i64), wrap(c.y as i64), wrap(c.z as i64)]
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (j, &xj) in positions.iter().enumerate() {
        let k = key(xj);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let cell = [wrap(k[0] + dx), wrap(k[1] + dy), wrap(k[2] + dz)];
                    for &i in grid.get(&cell).into_iter().flatten() {
                        let d = distance(positions[i], xj, box_side_cm);
                        if d < min_d {
                            return Some((i.min(j), i.max(j), d));
                        }
                    }
                }
            }
        }
        grid.entry(k).or_default().push(j);
    }
    None
}
