//! Groups of nodes solved together in a Gauss–Seidel sweep: the nodes of one crack of the
//! higher-order model ([`crate::galerkin`]), or of a cluster of strongly coupled cracks
//! ([`super::clusters`]).
//!
//! The nodes of a crack are strongly coupled (their stiffness is the discretised
//! hypersingular operator `S⁻ᵀ diag(k n) S⁻¹`, whose eigenvalues run from `k` to `k M`),
//! so point Gauss–Seidel needs many sweeps, and every node move of a sweep pays for the
//! update of all its near neighbours. A block sweep instead iterates one group's nodes
//! among themselves (updating only the couplings inside the group, `O(group row)` per
//! node solve) until none moves by more than the tolerance, then passes the group's net
//! change to the other groups once (`O(row)` per node). Every node is still solved by
//! [`super::node_step`] against its environment, so the converged step is the same fixed
//! point as node by node, with the same exactness for a single uncoupled node; only the
//! order of the node solves differs. A group of at least
//! [`super::LargeOptions::newton_min_nodes`] nodes is solved first by the active-set
//! Newton iteration of [`super::group_newton`] (exact linear solves per set of regimes),
//! the point sweep then only where that iteration gives up. The outer work list holds
//! groups: a group is visited again when the forces on one of its nodes changed by more
//! than the tolerance since it was solved.
//!
//! Memory: the node lists and a copy of the couplings inside the groups
//! (`36 Σ_g (group row nonzeros)` bytes).

use super::node_operator::NodeOperator;
use super::operator::Block;

/// Groups of nodes and the couplings inside each group (module doc).
#[derive(Debug, Clone)]
pub struct NodeGroups {
    starts: Vec<usize>,
    members: Vec<u32>,
    group_of: Vec<u32>,
    inner_ptr: Vec<usize>,
    inner_col: Vec<u32>,
    inner_blk: Vec<Block>,
}

impl NodeGroups {
    /// Groups of `sizes[g]` consecutive nodes (in order, summing to `op.n()`, each ≥ 1)
    /// with the couplings of `op` inside each group.
    ///
    /// # Panics
    /// If the sizes do not cover the operator's nodes or one is zero (a programming
    /// error: the sizes are a mode layout's).
    pub fn contiguous(op: &(impl NodeOperator + ?Sized), sizes: &[usize]) -> Self {
        assert!(sizes.iter().all(|&s| s >= 1), "every group holds a node");
        assert_eq!(sizes.iter().sum::<usize>(), op.n(), "groups cover the nodes");
        let mut groups = Vec::with_capacity(sizes.len());
        let mut start = 0;
        for &s in sizes {
            groups.push((start..start + s).collect::<Vec<usize>>());
            start += s;
        }
        Self::from_lists(op, &groups)
    }

    /// Groups given as node lists (every node of `op` in exactly one list, each list
    /// non-empty; a list is swept in its order) with the couplings of `op` inside each.
    ///
    /// # Panics
    /// If the lists do not partition the operator's nodes (a programming error: the
    /// lists are built from a mode layout).
    pub fn from_lists(op: &(impl NodeOperator + ?Sized), groups: &[Vec<usize>]) -> Self {
        let n = op.n();
        const NONE: u32 = u32::MAX;
        let mut group_of = vec![NONE; n];
        let mut starts = Vec::with_capacity(groups.len() + 1);
        let mut members = Vec::with_capacity(n);
        starts.push(0);
        for (g, list) in groups.iter().enumerate() {
            assert!(!list.is_empty(), "every group holds a node");
            for &j in list {
                assert!(j < n && group_of[j] == NONE, "groups partition the nodes");
                group_of[j] = g as u32;
                members.push(j as u32);
            }
            starts.push(members.len());
        }
        assert_eq!(members.len(), n, "groups cover the nodes");
        let mut inner_ptr = Vec::with_capacity(n + 1);
        inner_ptr.push(0);
        let (mut inner_col, mut inner_blk) = (Vec::new(), Vec::new());
        for j in 0..n {
            let (cols, blocks) = op.near_row(j);
            for (&i, b) in cols.iter().zip(blocks) {
                if group_of[i as usize] == group_of[j] {
                    inner_col.push(i);
                    inner_blk.push(*b);
                }
            }
            inner_ptr.push(inner_col.len());
        }
        NodeGroups {
            starts,
            members,
            group_of,
            inner_ptr,
            inner_col,
            inner_blk,
        }
    }

    /// Number of groups.
    pub fn len(&self) -> usize {
        self.starts.len() - 1
    }

    /// True if there is no group.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.group_of.len()
    }

    /// The nodes of group `g`, in sweep order.
    #[inline]
    pub fn nodes(&self, g: usize) -> &[u32] {
        &self.members[self.starts[g]..self.starts[g + 1]]
    }

    /// The largest group's node count.
    pub fn max_size(&self) -> usize {
        self.starts.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0)
    }

    /// The group of node `j`.
    #[inline]
    pub fn group_of(&self, j: usize) -> usize {
        self.group_of[j] as usize
    }

    /// Couplings of row `j` inside its group (as [`NodeOperator::near_row`]).
    #[inline]
    pub fn inner_row(&self, j: usize) -> (&[u32], &[Block]) {
        let (s, e) = (self.inner_ptr[j], self.inner_ptr[j + 1]);
        (&self.inner_col[s..e], &self.inner_blk[s..e])
    }

    /// Bytes at most held by the Newton factorisations of the groups of at least
    /// `min_nodes` nodes ([`super::group_newton`]: one `2m × 2m` LU per group of `m` nodes).
    pub fn newton_bytes(&self, min_nodes: usize) -> usize {
        self.starts
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|&m| m >= min_nodes)
            .map(|m| 32 * m * m + 40 * m)
            .sum()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.starts.len() * 8
            + self.members.len() * 4
            + self.group_of.len() * 4
            + self.inner_ptr.len() * 8
            + self.inner_col.len() * 36
    }
}
