//! Groups of nodes solved together in a Gauss–Seidel sweep: the nodes of one crack of the
//! higher-order model ([`crate::galerkin`]).
//!
//! The nodes of a crack are strongly coupled (their stiffness is the discretised
//! hypersingular operator `S⁻ᵀ diag(k n) S⁻¹`, whose eigenvalues run from `k` to `k M`),
//! so point Gauss–Seidel needs many sweeps, and every node move of a sweep pays for the
//! update of all its near neighbours. A block sweep instead iterates one crack's nodes
//! among themselves (updating only the couplings inside the crack, `O(M)` per node solve)
//! until none moves by more than the tolerance, then passes the crack's net change to
//! the other cracks once (`O(row)` per node). Every node is still solved by
//! [`super::node_step`] against its environment, so the converged step is the same fixed
//! point as node by node, with the same exactness for a single uncoupled node; only the
//! order of the node solves differs. The outer work list holds groups: a group is
//! visited again when a node of another group that it is coupled to moved by more than
//! the tolerance.
//!
//! Memory: a copy of the couplings inside the groups (`36 Σ M_j²` bytes).

use super::node_operator::NodeOperator;
use super::operator::Block;

/// Contiguous groups of nodes and the couplings inside each group (module doc).
#[derive(Debug, Clone)]
pub struct NodeGroups {
    starts: Vec<usize>,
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
        let n = op.n();
        assert!(sizes.iter().all(|&s| s >= 1), "every group holds a node");
        assert_eq!(sizes.iter().sum::<usize>(), n, "groups cover the nodes");
        let mut starts = Vec::with_capacity(sizes.len() + 1);
        let mut group_of = Vec::with_capacity(n);
        starts.push(0);
        for (g, &s) in sizes.iter().enumerate() {
            group_of.extend(std::iter::repeat_n(g as u32, s));
            starts.push(starts[g] + s);
        }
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

    /// The nodes of group `g`.
    pub fn range(&self, g: usize) -> std::ops::Range<usize> {
        self.starts[g]..self.starts[g + 1]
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

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.starts.len() * 8 + self.group_of.len() * 4 + self.inner_ptr.len() * 8 + self.inner_col.len() * 36
    }
}
