//! Connected components of a contact graph: one union-find (union by size, path halving)
//! behind the test pebbles' main body, carving's main body (paper §2.2) and the collision
//! outcome's fragments.

/// Disjoint sets over the monomer indices `0..n`.
#[derive(Debug, Clone)]
pub struct DisjointSets {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl DisjointSets {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    /// The root of `x`'s set (halves the path on the way).
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = self.parent[x as usize];
        }
        x
    }

    /// Joins the sets of `a` and `b` (the larger set's root stays the root).
    pub fn union(&mut self, a: u32, b: u32) {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        if self.size[ra as usize] < self.size[rb as usize] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb as usize] = ra;
        self.size[ra as usize] += self.size[rb as usize];
    }

    /// Every element's label: the smallest element of its set, so labels do not depend on the
    /// order of the unions.
    pub fn smallest_member_labels(&mut self) -> Vec<usize> {
        let n = self.parent.len();
        let mut first_of_root = vec![usize::MAX; n];
        (0..n)
            .map(|k| {
                let r = self.find(k as u32) as usize;
                if first_of_root[r] == usize::MAX {
                    first_of_root[r] = k;
                }
                first_of_root[r]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles and a singleton: the sets and their smallest-member labels, whatever the
    /// order of the unions (hand-drawn graph).
    #[test]
    fn sets_and_labels_of_a_small_graph() {
        for edges in [
            [(0, 1), (1, 2), (4, 5), (5, 6)],
            [(6, 5), (2, 1), (5, 4), (1, 0)],
        ] {
            let mut ds = DisjointSets::new(7);
            for (a, b) in edges {
                ds.union(a, b);
            }
            assert_eq!(ds.find(2), ds.find(0));
            assert_ne!(ds.find(2), ds.find(4));
            assert_eq!(ds.smallest_member_labels(), vec![0, 0, 0, 3, 4, 4, 4]);
        }
    }
}
