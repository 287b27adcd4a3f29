//! Outcome classification (stick / bounce / fragment) from the connected components of the
//! contact graph, and the single-body check for input pebbles.

use serde::{Deserialize, Serialize};

use crate::measure::{Label, PEBBLE_A};
use jkr_contact::contact_graph::DisjointSets;

/// The outcome of one collision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// One body holds more than half of all monomers (so it holds monomers of both pebbles).
    Stick,
    /// No such body, and the two largest bodies are each at least half a pebble and each made
    /// mostly of one pebble.
    Bounce,
    /// Anything else: the largest fragment holds at most half of all monomers and the pebbles
    /// did not come apart as two bodies.
    Fragment,
    /// No cross contact formed at any sample, and the pebbles now recede (they missed or
    /// passed through each other): not a collision (crate::guards).
    #[serde(rename = "no_contact")]
    NoContact,
    /// The step cap came before the pebbles touched: not a collision (crate::guards).
    #[serde(rename = "step_cap_before_contact")]
    StepCapBeforeContact,
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Outcome::Stick => "stick",
            Outcome::Bounce => "bounce",
            Outcome::Fragment => "fragment",
            Outcome::NoContact => "no_contact",
            Outcome::StepCapBeforeContact => "step_cap_before_contact",
        })
    }
}

/// Component sizes of the contact graph on `n` vertices, largest first.
pub fn component_sizes(n: usize, pairs: &[(u32, u32)]) -> Vec<usize> {
    components(n, pairs)
        .into_iter()
        .map(|c| c.total())
        .collect()
}

/// One connected component, with how many of its monomers came from each pebble.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Component {
    from_a: usize,
    from_b: usize,
}

impl Component {
    fn total(&self) -> usize {
        self.from_a + self.from_b
    }
}

fn components(n: usize, pairs: &[(u32, u32)]) -> Vec<Component> {
    components_labelled(&vec![PEBBLE_A; n], pairs)
}

fn components_labelled(labels: &[Label], pairs: &[(u32, u32)]) -> Vec<Component> {
    let n = labels.len();
    let mut ds = DisjointSets::new(n);
    for &(i, j) in pairs {
        ds.union(i, j);
    }
    let mut by_root = vec![
        Component {
            from_a: 0,
            from_b: 0
        };
        n
    ];
    for (k, &l) in labels.iter().enumerate() {
        let r = ds.find(k as u32) as usize;
        if l == PEBBLE_A {
            by_root[r].from_a += 1;
        } else {
            by_root[r].from_b += 1;
        }
    }
    let mut out: Vec<Component> = by_root.into_iter().filter(|c| c.total() > 0).collect();
    // Largest first; ties broken by composition so the order is deterministic.
    out.sort_by(|x, y| y.total().cmp(&x.total()).then(y.from_a.cmp(&x.from_a)));
    out
}

/// The classified outcome with the numbers it was decided on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutcomeReport {
    /// stick / bounce / fragment.
    pub outcome: Outcome,
    /// Largest connected component's share of all monomers.
    pub largest_fragment_share: f64,
    /// Second-largest component's share of all monomers (0 if there is one component).
    pub second_fragment_share: f64,
    /// Number of connected components (single monomers count).
    pub n_fragments: usize,
}

/// Classifies the outcome from the final contact graph (see [`Outcome`] for the thresholds).
pub fn classify(labels: &[Label], pairs: &[(u32, u32)]) -> OutcomeReport {
    let comps = components_labelled(labels, pairs);
    let n_total = labels.len().max(1) as f64;
    let n_a = labels.iter().filter(|&&l| l == PEBBLE_A).count();
    let n_b = labels.len() - n_a;
    let share = |k: usize| comps.get(k).map_or(0.0, |c| c.total() as f64 / n_total);
    let (s1, s2) = (share(0), share(1));
    let outcome = if s1 > 0.5 {
        Outcome::Stick
    } else if comps.len() >= 2 {
        // Two bodies, each at least half a pebble, each mostly (> 1/2) one pebble, not the same one.
        let mostly = |c: &Component| {
            if c.from_a * 2 > c.total() {
                Some((PEBBLE_A, c.from_a, n_a))
            } else if c.from_b * 2 > c.total() {
                Some((1, c.from_b, n_b))
            } else {
                None
            }
        };
        match (mostly(&comps[0]), mostly(&comps[1])) {
            (Some((la, ca, na)), Some((lb, cb, nb)))
                if la != lb && 2 * ca >= na && 2 * cb >= nb =>
            {
                Outcome::Bounce
            }
            _ => Outcome::Fragment,
        }
    } else {
        Outcome::Fragment
    };
    OutcomeReport {
        outcome,
        largest_fragment_share: s1,
        second_fragment_share: s2,
        n_fragments: comps.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::PEBBLE_B;

    fn chain(start: u32, len: u32) -> Vec<(u32, u32)> {
        (start..start + len - 1).map(|k| (k, k + 1)).collect()
    }

    #[test]
    fn components_of_two_chains() {
        let mut pairs = chain(0, 4);
        pairs.extend(chain(4, 3));
        assert_eq!(component_sizes(8, &pairs), vec![4, 3, 1]);
    }

    #[test]
    fn stick_bounce_fragment() {
        let labels: Vec<Label> = (0..20)
            .map(|k| if k < 10 { PEBBLE_A } else { PEBBLE_B })
            .collect();
        let mut pairs = chain(0, 10);
        pairs.extend(chain(10, 10));
        // Two intact pebbles, not touching: bounce.
        let r = classify(&labels, &pairs);
        assert_eq!(r.outcome, Outcome::Bounce);
        assert_eq!((r.largest_fragment_share, r.n_fragments), (0.5, 2));
        // One cross contact: one body, stick.
        let mut stuck = pairs.clone();
        stuck.push((9, 10));
        let r = classify(&labels, &stuck);
        assert_eq!((r.outcome, r.largest_fragment_share), (Outcome::Stick, 1.0));
        // Both pebbles broken in halves or smaller: fragment.
        let broken: Vec<(u32, u32)> = pairs
            .iter()
            .copied()
            .filter(|&(i, _)| i != 4 && i != 14)
            .collect();
        assert_eq!(classify(&labels, &broken).outcome, Outcome::Fragment);
        // A chipped but mostly intact pair of pebbles still bounces (each keeps >= half).
        let chipped: Vec<(u32, u32)> = pairs.iter().copied().filter(|&(i, _)| i != 7).collect();
        assert_eq!(classify(&labels, &chipped).outcome, Outcome::Bounce);
    }
}
