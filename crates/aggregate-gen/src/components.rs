//! Connected components of the contact graph: the carved pebble keeps only its main body
//! (paper §2.2: "remove any monomers that are not connected to the main body").

use jkr_contact::contact_graph::DisjointSets;

use crate::format::Aggregate;

/// Component label of every monomer (labels are the smallest monomer index of the component).
pub(crate) fn component_labels(agg: &Aggregate) -> Vec<usize> {
    let mut sets = DisjointSets::new(agg.monomers());
    for c in &agg.state.contacts {
        sets.union(c.i as u32, c.j as u32);
    }
    sets.smallest_member_labels()
}

/// Keeps the monomers listed in `keep` (ascending), with the contacts among them, renumbered
/// in the same order (so `i < j` is preserved).
pub(crate) fn subset(agg: &Aggregate, keep: &[usize]) -> Aggregate {
    debug_assert!(keep.windows(2).all(|w| w[0] < w[1]));
    let mut new_id = vec![usize::MAX; agg.monomers()];
    for (k, &old) in keep.iter().enumerate() {
        new_id[old] = k;
    }
    let mut out = agg.clone();
    out.state.positions_cm = keep.iter().map(|&k| agg.state.positions_cm[k]).collect();
    out.state.velocities_cm_s = keep.iter().map(|&k| agg.state.velocities_cm_s[k]).collect();
    out.state.angular_velocities_rad_s = keep
        .iter()
        .map(|&k| agg.state.angular_velocities_rad_s[k])
        .collect();
    out.state.contacts = agg
        .state
        .contacts
        .iter()
        .filter(|c| new_id[c.i] != usize::MAX && new_id[c.j] != usize::MAX)
        .map(|c| {
            let mut c = *c;
            c.i = new_id[c.i];
            c.j = new_id[c.j];
            c
        })
        .collect();
    out
}

/// The largest connected component of the contact graph (ties: the one holding the lowest
/// monomer index), monomers renumbered in their original order. Provenance is kept as is.
pub fn largest_connected_component(agg: &Aggregate) -> Aggregate {
    let labels = component_labels(agg);
    let mut size = vec![0usize; labels.len()];
    for &l in &labels {
        size[l] += 1;
    }
    let Some(best) = (0..size.len()).max_by_key(|&l| (size[l], std::cmp::Reverse(l))) else {
        return agg.clone();
    };
    let keep: Vec<usize> = (0..labels.len()).filter(|&k| labels[k] == best).collect();
    subset(agg, &keep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::ContactRecord;
    use glam::DVec3;
    use jkr_contact::Material;

    #[test]
    fn keeps_the_biggest_piece_and_remaps_contacts() {
        let pos: Vec<DVec3> = (0..6).map(|k| DVec3::new(k as f64, 0.0, 0.0)).collect();
        let mut agg = Aggregate::at_rest(Material::ice(), pos);
        for (i, j) in [(0, 1), (2, 3), (3, 5)] {
            agg.state
                .contacts
                .push(ContactRecord::fresh(i, j, [0; 3], DVec3::X));
        }
        let lcc = largest_connected_component(&agg);
        assert_eq!(lcc.monomers(), 3);
        assert_eq!(lcc.state.positions_cm[2].x, 5.0);
        let pairs: Vec<_> = lcc.state.contacts.iter().map(|c| (c.i, c.j)).collect();
        assert_eq!(pairs, vec![(0, 1), (1, 2)]);
        lcc.validate().unwrap();
    }
}
