//! The fixed sparsity layout of the step's conic program.
//!
//! ```text
//!  z = [ v (n_v) | γ_0 … γ_{S−1} (3 each) ]          primal variables
//!  v = [ x₀ θ₀ | x₁ θ₁ | … | x_{N−1} θ_{N−1} | x_N ]   4 per node (3 position, 1 roll), n_v = 4N + 3
//!
//!  P = triu(blkdiag(H, R))  H banded: axial (2 nodes), bending (3 nodes), twist (2 rolls) blocks
//!  A = [ G   0 ]  n_eq equality rows (the handle's pin and prescribed motion, zero cone)
//!      [ −SJ −SR ]  3 rows per contact slot (one second-order cone each)
//! ```
//!
//! Contact slots, in this order: one per node (0 … N), one per segment at its midpoint
//! (0 … N−1), then the cecum-cap slot on the tip node. A slot's *stencil* says how its contact
//! point moves with the nodes (its node, or the two end nodes of its segment, with the lever
//! ratios of the contact point set at every step) and which roll angles slide it
//! tangentially.
//!
//! Every entry that can ever be nonzero is declared once here, so a step only writes values
//! (`nzval`) at precomputed indices: no allocation, no search. Clarabel receives the program
//! restricted to the slots near the wall ([`crate::conic::solve::Restriction`], a gather from
//! this layout); its symbolic factorisation is reused by every data update until that set of
//! slots changes.

use crate::sparse::{add_upper_block, upper_block_indices, Pattern, PatternBuilder};

/// Index of node `i`'s first position coordinate in v.
#[inline]
#[must_use]
pub fn xdof(i: usize) -> usize {
    4 * i
}

/// Index of segment `j`'s roll angle in v.
#[inline]
#[must_use]
pub fn tdof(j: usize) -> usize {
    4 * j + 3
}

/// Marker for "no entry" in the index tables.
pub const NONE: usize = usize::MAX;

/// Where a contact slot acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlotKind {
    /// Node `i` against the tube wall.
    Node(usize),
    /// The midpoint of segment `j` (between nodes j and j+1) against the tube wall.
    Segment(usize),
    /// The tip node against the cecum cap.
    Cap,
}

/// The stencil and index tables of one contact slot.
#[derive(Debug, Clone)]
pub struct SlotLayout {
    pub kind: SlotKind,
    /// Nodes carrying the contact point; `n_nodes` of them (their weights, the lever ratios,
    /// are per step: [`crate::contact::SlotGeom::w`]).
    pub nodes: [usize; 2],
    pub n_nodes: usize,
    /// Roll columns sliding the contact point tangentially and their weights; `n_rolls`.
    pub rolls: [usize; 2],
    pub roll_w: [f64; 2],
    pub n_rolls: usize,
    /// A indices: [row][stencil node][position component].
    pub x_idx: [[[usize; 3]; 2]; 3],
    /// A indices of the roll columns on the two tangent rows: [tangent row][roll].
    pub t_idx: [[usize; 2]; 2],
    /// A indices of the γ diagonal (−S R).
    pub g_idx: [usize; 3],
    /// P indices (row-major 3×3 local pairs, [`NONE`] below the diagonal) of the blocks
    /// coupling stencil nodes a and b: `h_idx[a][b]`, for the wall-curvature stiffness.
    pub h_idx: [[[usize; 9]; 2]; 2],
    /// Deformable colon: the window of colon nodes whose velocities may move this slot's wall
    /// point (`n_colon` of them, consecutive; none for a rigid colon).
    pub colon: [usize; COLON_WINDOW],
    pub n_colon: usize,
    /// A indices of the colon window's columns: [row][window node][position component].
    pub c_idx: [[[usize; 3]; COLON_WINDOW]; 3],
}

/// Colon nodes in a slot's window (two elements).
pub const COLON_WINDOW: usize = 3;

/// The deformable colon's part of a layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColonLayout {
    /// Number of colon nodes.
    pub n_nodes: usize,
    /// First colon node of each slot's window (wall slots; the cap's is the last node).
    pub windows: Vec<usize>,
}

/// Fixed structure of the conic program of a scope with `n_seg` segments.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Number of segments N.
    pub n_seg: usize,
    /// Number of generalized velocities.
    pub n_v: usize,
    /// Number of contact slots.
    pub n_slots: usize,
    /// Number of equality rows.
    pub n_eq: usize,
    /// Pattern of P (upper triangle).
    pub p_pat: Pattern,
    /// Pattern of A.
    pub a_pat: Pattern,
    /// P index of every diagonal entry.
    pub diag_idx: Vec<usize>,
    /// P indices of each axial spring's 6×6 block (row-major, [`NONE`] below the diagonal).
    pub axial_idx: Vec<Vec<usize>>,
    /// P indices of each bending joint's 6×6 (clamp) or 9×9 block.
    pub bend_idx: Vec<Vec<usize>>,
    /// P indices of each twist joint's 1×1 (clamp) or 2×2 block.
    pub twist_idx: Vec<Vec<usize>>,
    /// A indices of the equality rows: per row, (column, index).
    pub eq_idx: Vec<Vec<(usize, usize)>>,
    /// The contact slots.
    pub slots: Vec<SlotLayout>,
    /// Number of the scope's generalized velocities (4N + 3); colon velocities follow.
    pub n_scope_v: usize,
    /// The deformable colon's node count and slot windows (None: rigid colon).
    pub colon: Option<ColonLayout>,
    /// P indices of each colon element's axial 6×6 block and each interior colon node's
    /// bending 9×9 block.
    pub colon_axial_idx: Vec<Vec<usize>>,
    pub colon_bend_idx: Vec<Vec<usize>>,
    /// Held velocities (anchored colon nodes, planar mode): their P rows and columns are
    /// replaced by the identity, their q entries and A columns by zero, so they solve to 0.
    pub frozen: Vec<usize>,
    /// P indices of the off-diagonal entries in frozen rows or columns.
    pub frozen_p: Vec<usize>,
    /// A indices in frozen columns.
    pub frozen_a: Vec<usize>,
}

/// Upper-triangle P indices of the 3×3 block (rows of node a, columns of node b), row-major.
fn block3(p: &Pattern, a: usize, b: usize) -> [usize; 9] {
    let mut out = [NONE; 9];
    for r in 0..3 {
        for c in 0..3 {
            let (i, j) = (xdof(a) + r, xdof(b) + c);
            if i <= j {
                out[3 * r + c] = p.index(i, j);
            }
        }
    }
    out
}

impl Layout {
    /// The layout for `n` segments, with the cap slot if `cap`, and `n_eq` equality rows
    /// (first the lateral pin and the axial row of the handle node, then its roll row).
    #[must_use]
    pub fn new(n: usize, cap: bool, n_eq: usize) -> Layout {
        Layout::build(n, cap, n_eq, None, &[])
    }

    /// The layout of a scope of `n` segments with a deformable colon (`colon`) and the held
    /// velocities `frozen` (indices in v).
    #[must_use]
    pub fn build(
        n: usize,
        cap: bool,
        n_eq: usize,
        colon: Option<ColonLayout>,
        frozen: &[usize],
    ) -> Layout {
        let n_nodes = n + 1;
        let n_scope_v = 4 * n + 3;
        let n_cn = colon.as_ref().map_or(0, |c| c.n_nodes);
        let n_v = n_scope_v + 3 * n_cn;
        let cx = |c: usize| {
            let k = n_scope_v + 3 * c;
            [k, k + 1, k + 2]
        };
        let nx = |i: usize| [xdof(i), xdof(i) + 1, xdof(i) + 2];
        let mut kinds: Vec<SlotKind> = (0..n_nodes).map(SlotKind::Node).collect();
        kinds.extend((0..n).map(SlotKind::Segment));
        if cap {
            kinds.push(SlotKind::Cap);
        }
        let n_slots = kinds.len();
        let mut pb = PatternBuilder::default();
        let mut axial_dofs = Vec::new();
        let mut bend_dofs = Vec::new();
        let mut twist_dofs = Vec::new();
        for j in 0..n {
            let d: Vec<usize> = nx(j).into_iter().chain(nx(j + 1)).collect();
            add_upper_block(&mut pb, &d);
            axial_dofs.push(d);
        }
        // Bending joint 0 (clamp): nodes 0, 1. Joints i ≥ 1: nodes i-1, i, i+1.
        bend_dofs.push(nx(0).into_iter().chain(nx(1)).collect::<Vec<_>>());
        for i in 1..n {
            bend_dofs.push(
                nx(i - 1)
                    .into_iter()
                    .chain(nx(i))
                    .chain(nx(i + 1))
                    .collect(),
            );
        }
        for d in &bend_dofs {
            add_upper_block(&mut pb, d);
        }
        twist_dofs.push(vec![tdof(0)]);
        for i in 1..n {
            twist_dofs.push(vec![tdof(i - 1), tdof(i)]);
        }
        for d in &twist_dofs {
            add_upper_block(&mut pb, d);
        }
        let mut colon_axial_dofs = Vec::new();
        let mut colon_bend_dofs = Vec::new();
        for e in 0..n_cn.saturating_sub(1) {
            let d: Vec<usize> = cx(e).into_iter().chain(cx(e + 1)).collect();
            add_upper_block(&mut pb, &d);
            colon_axial_dofs.push(d);
        }
        for i in 1..n_cn.saturating_sub(1) {
            let d: Vec<usize> = cx(i - 1)
                .into_iter()
                .chain(cx(i))
                .chain(cx(i + 1))
                .collect();
            add_upper_block(&mut pb, &d);
            colon_bend_dofs.push(d);
        }
        for k in 0..n_v {
            pb.add(k, k);
        }
        for k in 0..3 * n_slots {
            pb.add(n_v + k, n_v + k);
        }
        let n_z = n_v + 3 * n_slots;
        let p_pat = pb.build(n_z, n_z);
        let diag_idx = (0..n_z).map(|k| p_pat.index(k, k)).collect();
        let axial_idx = axial_dofs
            .iter()
            .map(|d| upper_block_indices(&p_pat, d))
            .collect();
        let bend_idx = bend_dofs
            .iter()
            .map(|d| upper_block_indices(&p_pat, d))
            .collect();
        let twist_idx = twist_dofs
            .iter()
            .map(|d| upper_block_indices(&p_pat, d))
            .collect();
        let colon_axial_idx = colon_axial_dofs
            .iter()
            .map(|d| upper_block_indices(&p_pat, d))
            .collect();
        let colon_bend_idx = colon_bend_dofs
            .iter()
            .map(|d| upper_block_indices(&p_pat, d))
            .collect();
        // Colon window of each slot: consecutive nodes from its window start.
        let window = |sl: usize, kind: SlotKind| -> ([usize; COLON_WINDOW], usize) {
            let mut w = [NONE; COLON_WINDOW];
            let Some(c) = colon.as_ref() else {
                return (w, 0);
            };
            let start = match kind {
                SlotKind::Cap => n_cn - 1,
                _ => c.windows[sl].min(n_cn - 1),
            };
            let count = COLON_WINDOW.min(n_cn - start);
            for (k, slot) in w.iter_mut().enumerate().take(count) {
                *slot = start + k;
            }
            (w, count)
        };
        // Stencils.
        let stencil = |kind: SlotKind| -> ([usize; 2], usize, [usize; 2], [f64; 2], usize) {
            match kind {
                SlotKind::Node(i) => {
                    // Roll of the two adjacent segments, shared equally (one at the ends).
                    let (rolls, roll_w, n_rolls) = if i == 0 {
                        ([tdof(0), NONE], [1.0, 0.0], 1)
                    } else if i == n {
                        ([tdof(n - 1), NONE], [1.0, 0.0], 1)
                    } else {
                        ([tdof(i - 1), tdof(i)], [0.5, 0.5], 2)
                    };
                    ([i, NONE], 1, rolls, roll_w, n_rolls)
                }
                SlotKind::Segment(j) => ([j, j + 1], 2, [tdof(j), NONE], [1.0, 0.0], 1),
                SlotKind::Cap => ([n, NONE], 1, [NONE, NONE], [0.0, 0.0], 0),
            }
        };

        // A: eq rows then 3 rows per slot.
        let mut ab = PatternBuilder::default();
        let mut eq_cols: Vec<Vec<usize>> = Vec::new();
        for r in 0..n_eq {
            let cols: Vec<usize> = if r < 3 { nx(0).to_vec() } else { vec![tdof(0)] };
            for &c in &cols {
                ab.add(r, c);
            }
            eq_cols.push(cols);
        }
        for (sl, &kind) in kinds.iter().enumerate() {
            let (nodes, nn, rolls, _, nr) = stencil(kind);
            let r0 = n_eq + 3 * sl;
            for r in 0..3 {
                for &node in nodes.iter().take(nn) {
                    for c in nx(node) {
                        ab.add(r0 + r, c);
                    }
                }
                ab.add(r0 + r, n_v + 3 * sl + r);
            }
            for r in 1..3 {
                for &col in rolls.iter().take(nr) {
                    ab.add(r0 + r, col);
                }
            }
            let (cw, ncw) = window(sl, kind);
            for r in 0..3 {
                for &c in cw.iter().take(ncw) {
                    for col in cx(c) {
                        ab.add(r0 + r, col);
                    }
                }
            }
        }
        let m = n_eq + 3 * n_slots;
        let a_pat = ab.build(m, n_z);
        let eq_idx = eq_cols
            .iter()
            .enumerate()
            .map(|(r, cols)| cols.iter().map(|&c| (c, a_pat.index(r, c))).collect())
            .collect();
        let slots = kinds
            .iter()
            .enumerate()
            .map(|(sl, &kind)| {
                let (nodes, n_nodes_s, rolls, roll_w, n_rolls) = stencil(kind);
                let r0 = n_eq + 3 * sl;
                let mut x_idx = [[[NONE; 3]; 2]; 3];
                let mut g_idx = [0usize; 3];
                for r in 0..3 {
                    for (a, &node) in nodes.iter().take(n_nodes_s).enumerate() {
                        for (c, col) in nx(node).into_iter().enumerate() {
                            x_idx[r][a][c] = a_pat.index(r0 + r, col);
                        }
                    }
                    g_idx[r] = a_pat.index(r0 + r, n_v + 3 * sl + r);
                }
                let mut t_idx = [[NONE; 2]; 2];
                for r in 0..2 {
                    for (k, &col) in rolls.iter().take(n_rolls).enumerate() {
                        t_idx[r][k] = a_pat.index(r0 + 1 + r, col);
                    }
                }
                let mut h_idx = [[[NONE; 9]; 2]; 2];
                for a in 0..n_nodes_s {
                    for b in 0..n_nodes_s {
                        h_idx[a][b] = block3(&p_pat, nodes[a], nodes[b]);
                    }
                }
                let (cw, ncw) = window(sl, kind);
                let mut c_idx = [[[NONE; 3]; COLON_WINDOW]; 3];
                for r in 0..3 {
                    for (k, &c) in cw.iter().take(ncw).enumerate() {
                        for (q, col) in cx(c).into_iter().enumerate() {
                            c_idx[r][k][q] = a_pat.index(r0 + r, col);
                        }
                    }
                }
                SlotLayout {
                    colon: cw,
                    n_colon: ncw,
                    c_idx,
                    kind,
                    nodes,
                    n_nodes: n_nodes_s,
                    rolls,
                    roll_w,
                    n_rolls,
                    x_idx,
                    t_idx,
                    g_idx,
                    h_idx,
                }
            })
            .collect();
        let mut is_frozen = vec![false; n_v];
        for &k in frozen {
            is_frozen[k] = true;
        }
        let mut frozen_p = Vec::new();
        for c in 0..p_pat.n {
            for k in p_pat.colptr[c]..p_pat.colptr[c + 1] {
                let r = p_pat.rowval[k];
                if r != c && r < n_v && c < n_v && (is_frozen[r] || is_frozen[c]) {
                    frozen_p.push(k);
                }
            }
        }
        let mut frozen_a = Vec::new();
        for &c in frozen {
            frozen_a.extend(a_pat.colptr[c]..a_pat.colptr[c + 1]);
        }
        Layout {
            n_scope_v,
            colon,
            colon_axial_idx,
            colon_bend_idx,
            frozen: frozen.to_vec(),
            frozen_p,
            frozen_a,
            n_seg: n,
            n_v,
            n_slots,
            n_eq,
            p_pat,
            a_pat,
            diag_idx,
            axial_idx,
            bend_idx,
            twist_idx,
            eq_idx,
            slots,
        }
    }

    /// Index of colon node `c`'s first position coordinate in v.
    #[inline]
    #[must_use]
    pub fn cdof(&self, c: usize) -> usize {
        self.n_scope_v + 3 * c
    }

    /// Position of colon node `c` in slot `sl`'s window, if there.
    #[inline]
    #[must_use]
    pub fn window_position(&self, sl: usize, c: usize) -> Option<usize> {
        let s = &self.slots[sl];
        s.colon.iter().take(s.n_colon).position(|&w| w == c)
    }

    /// Number of primal variables (velocities and impulses).
    #[must_use]
    pub fn n_z(&self) -> usize {
        self.n_v + 3 * self.n_slots
    }

    /// Number of constraint rows.
    #[must_use]
    pub fn n_rows(&self) -> usize {
        self.n_eq + 3 * self.n_slots
    }

    /// Number of wall sample points (node and segment slots): the warm-start table size.
    #[must_use]
    pub fn n_points(&self) -> usize {
        2 * self.n_seg + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stencils_cover_every_segment_and_share_roll_by_weights_summing_to_one() {
        let l = Layout::new(4, true, 4);
        assert_eq!(l.n_slots, 5 + 4 + 1);
        for s in &l.slots {
            let wr: f64 = s.roll_w.iter().take(s.n_rolls).sum();
            assert!(s.n_rolls == 0 || (wr - 1.0).abs() < 1e-15);
        }
        assert_eq!(l.slots[5].kind, SlotKind::Segment(0));
        assert_eq!(l.slots[5].nodes, [0, 1]);
        assert_eq!(l.slots[9].kind, SlotKind::Cap);
        // A segment point's coupling blocks are inside the axial spring's pattern.
        assert_eq!(l.slots[6].h_idx[0][1][0], l.p_pat.index(xdof(1), xdof(2)));
    }
}
