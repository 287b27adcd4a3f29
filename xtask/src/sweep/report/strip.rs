//! The report's collision previews: per material, collision-sim's `strip.png` (a few frames of
//! the y-z projection, contact points highlighted) of the grid's middle fiducial point, copied
//! into `report/` (a file copy: the sweep's cost does not change).

use std::path::Path;

use super::super::grid::PebbleKind;
use super::super::records::PointResult;
use super::super::store::{self, Store};
use super::figures::Figs;

/// The middle of a sorted, deduplicated list of values (the lower one of two middles).
fn middle(mut v: Vec<f64>) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup();
    v.get(v.len().saturating_sub(1) / 2).copied()
}

/// The point whose strip the report shows for `material`: fiducial pebbles (any kind when
/// there are none), the middle phi_s, then the middle v0 there, the first orientation.
pub(super) fn preview_point<'a>(
    points: &'a [PointResult],
    material: &str,
) -> Option<&'a PointResult> {
    let mine: Vec<&PointResult> = points.iter().filter(|p| p.material == material).collect();
    let fiducial: Vec<&PointResult> = mine
        .iter()
        .copied()
        .filter(|p| p.pebble_kind == PebbleKind::Fiducial)
        .collect();
    let pool = if fiducial.is_empty() { mine } else { fiducial };
    let phi = middle(pool.iter().map(|p| p.phi_s).collect())?;
    let at_phi: Vec<&PointResult> = pool.into_iter().filter(|p| p.phi_s == phi).collect();
    let v0 = middle(at_phi.iter().map(|p| p.v0_cm_s).collect())?;
    at_phi
        .into_iter()
        .filter(|p| p.v0_cm_s == v0)
        .min_by_key(|p| p.orientation)
}

/// Copies the preview strip of each material's [`preview_point`] to
/// `report/strip_<material>.png` and lists it with the figures; a missing strip is a note.
pub(super) fn copy_previews(
    store: &Store,
    materials: &[String],
    points: &[PointResult],
    report: &Path,
    figs: &mut Figs,
    notes: &mut Vec<String>,
) {
    for name in materials {
        let Some(p) = preview_point(points, name) else {
            continue;
        };
        let src = store.point_dir(&p.id).join("strip.png");
        let file = format!("strip_{name}.png");
        let copied = std::fs::read(&src)
            .map_err(|e| format!("{}: {e}", src.display()))
            .and_then(|bytes| {
                store::write_atomic(&report.join(&file), &bytes).map_err(|e| e.to_string())
            });
        match copied {
            Ok(()) => figs.push((
                file,
                format!(
                    "Collision preview ({name}, fiducial-like point {}: phi_s = {}, v0 = {} \
                     cm/s, {}): the y-z projection at five times from the start to the end of \
                     the run, monomers blue, contact points orange (collision-sim's strip.png).",
                    p.id, p.phi_s, p.v0_cm_s, p.measure.outcome
                ),
            )),
            Err(e) => notes.push(format!("collision preview of {name} not copied: {e}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn middle_is_the_lower_median_of_distinct_values() {
        assert_eq!(middle(vec![]), None);
        assert_eq!(middle(vec![3.0]), Some(3.0));
        assert_eq!(middle(vec![4.0, 1.0, 2.0, 2.0]), Some(2.0));
        assert_eq!(middle(vec![0.2, 0.4, 0.3]), Some(0.3));
    }
}
