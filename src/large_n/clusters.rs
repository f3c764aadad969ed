//! Clusters of strongly coupled cracks of the higher-order model, swept as one node
//! group ([`super::groups`]).
//!
//! A block Gauss–Seidel sweep over crack groups converges slowly where two cracks are so
//! close that the coupling between them is of the size of their own stiffness (nearly
//! touching neighbours, a small crack by a large one): each group's solve is undone in
//! part by its neighbour's, and the pair ping-pongs. [`crack_clusters`] merges such
//! cracks into one group so that the inner sweep iterates their nodes together.
//!
//! The coupling measure of cracks `c`, `d` is `ρ_cd = ‖K_cd‖_F / sqrt(‖K_cc‖_F ‖K_dd‖_F)`
//! over the near blocks of the node operator (Frobenius norms of the crack blocks, the
//! diagonal `k_j` included in `K_cc`): a cheap proxy for the block-Jacobi coupling
//! `‖K_cc^{-1/2} K_cd K_dd^{-1/2}‖`. Pairs are merged in decreasing `ρ` (union–find) while
//! `ρ ≥ threshold` and the merged group holds at most `max_nodes` nodes. Cost: one pass
//! over the near rows, `O(nnz)`, and a sort of the coupled crack pairs.

use super::node_operator::NodeOperator;
use crate::error::InputError;
use std::collections::HashMap;

/// Settings of [`crack_clusters`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterOptions {
    /// Merge two cracks when their coupling measure `ρ` (module doc) is at least this.
    /// Valid `> 0`; above 1 nothing merges in practice.
    pub threshold: f64,
    /// Largest node count of a merged group (a group of one crack may be larger).
    /// Valid `≥ 1`; 1 merges nothing.
    pub max_nodes: usize,
}

impl ClusterOptions {
    /// Check the ranges stated on each field (errors name `cluster_threshold`,
    /// `cluster_max_nodes`, the fields of [`super::LargeOptions`] they come from).
    pub fn validate(&self) -> Result<(), InputError> {
        if self.threshold.is_nan() || self.threshold <= 0.0 {
            return Err(InputError::invalid(
                "cluster_threshold",
                format!("must be > 0, got {}", self.threshold),
            ));
        }
        if self.max_nodes == 0 {
            return Err(InputError::invalid("cluster_max_nodes", "must be ≥ 1, got 0"));
        }
        Ok(())
    }
}

/// The coupling measure `ρ_cd` (module doc) of every pair of cracks `c < d` with a near
/// coupling in `op`, whose nodes are `sizes[c]` consecutive nodes per crack in order.
pub fn crack_couplings(op: &(impl NodeOperator + ?Sized), sizes: &[usize]) -> Vec<(usize, usize, f64)> {
    let crack_of = crack_of_nodes(sizes);
    assert_eq!(crack_of.len(), op.n(), "sizes cover the nodes");
    let mut own = vec![0.0; sizes.len()];
    let mut pair: HashMap<(u32, u32), f64> = HashMap::new();
    for (j, &c) in crack_of.iter().enumerate() {
        let k = op.diag(j);
        own[c as usize] += 2.0 * k * k;
        let (cols, blocks) = op.near_row(j);
        for (&i, b) in cols.iter().zip(blocks) {
            let d = crack_of[i as usize];
            let s = b.iter().map(|x| x * x).sum::<f64>();
            if d == c {
                own[c as usize] += s;
            } else if c < d {
                *pair.entry((c, d)).or_insert(0.0) += s;
            } else {
                *pair.entry((d, c)).or_insert(0.0) += s;
            }
        }
    }
    let mut out: Vec<(usize, usize, f64)> = pair
        .into_iter()
        .map(|((c, d), s)| {
            // Both directions of the pair were summed: ‖K_cd‖² + ‖K_dc‖² = 2 ‖K_cd‖².
            let rho = (0.5 * s).sqrt() / (own[c as usize].sqrt() * own[d as usize].sqrt()).sqrt();
            (c as usize, d as usize, rho)
        })
        .collect();
    out.sort_unstable_by_key(|&(c, d, _)| (c, d));
    out
}

/// Node groups of `op` (cracks of `sizes[c]` consecutive nodes in order): every crack
/// alone, except those merged by their coupling (module doc). Groups come in the order
/// of their first crack, a group's nodes in crack order; with nothing merged these are
/// the contiguous crack groups of [`super::NodeGroups::contiguous`].
pub fn crack_clusters(
    op: &(impl NodeOperator + ?Sized),
    sizes: &[usize],
    opts: &ClusterOptions,
) -> Vec<Vec<usize>> {
    let nc = sizes.len();
    let mut parent: Vec<usize> = (0..nc).collect();
    let mut nodes: Vec<usize> = sizes.to_vec();
    fn root(parent: &mut [usize], mut c: usize) -> usize {
        while parent[c] != c {
            parent[c] = parent[parent[c]];
            c = parent[c];
        }
        c
    }
    if opts.max_nodes > 1 {
        let mut pairs = crack_couplings(op, sizes);
        pairs.retain(|p| p.2 >= opts.threshold);
        pairs.sort_by(|a, b| b.2.total_cmp(&a.2).then((a.0, a.1).cmp(&(b.0, b.1))));
        for (c, d, _) in pairs {
            let (rc, rd) = (root(&mut parent, c), root(&mut parent, d));
            if rc != rd && nodes[rc] + nodes[rd] <= opts.max_nodes {
                let (lo, hi) = (rc.min(rd), rc.max(rd));
                parent[hi] = lo;
                nodes[lo] += nodes[hi];
            }
        }
    }
    let mut start = vec![0; nc + 1];
    for c in 0..nc {
        start[c + 1] = start[c] + sizes[c];
    }
    let mut index_of_root = vec![usize::MAX; nc];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for c in 0..nc {
        let r = root(&mut parent, c);
        if index_of_root[r] == usize::MAX {
            index_of_root[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[index_of_root[r]].extend(start[c]..start[c + 1]);
    }
    groups
}

fn crack_of_nodes(sizes: &[usize]) -> Vec<u32> {
    sizes
        .iter()
        .enumerate()
        .flat_map(|(c, &s)| std::iter::repeat_n(c as u32, s))
        .collect()
}
