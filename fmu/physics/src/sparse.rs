//! Fixed-pattern sparse matrices in CSC form (Clarabel's format) with precomputed slot
//! indices, so assembling a step only writes into `nzval` — no allocation, no search.

/// A CSC sparsity pattern under construction: collect `(row, col)` pairs, then freeze.
#[derive(Debug, Default, Clone)]
pub struct PatternBuilder {
    entries: Vec<(usize, usize)>,
}

impl PatternBuilder {
    /// Declares that `(row, col)` may be nonzero.
    pub fn add(&mut self, row: usize, col: usize) {
        self.entries.push((row, col));
    }

    /// Freezes into a CSC pattern of size `m × n`.
    #[must_use]
    pub fn build(mut self, m: usize, n: usize) -> Pattern {
        self.entries.sort_by_key(|&(r, c)| (c, r));
        self.entries.dedup();
        let mut colptr = vec![0usize; n + 1];
        let mut rowval = Vec::with_capacity(self.entries.len());
        for &(r, c) in &self.entries {
            assert!(r < m && c < n, "entry ({r}, {c}) outside {m}x{n}");
            colptr[c + 1] += 1;
            rowval.push(r);
        }
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        Pattern {
            m,
            n,
            colptr,
            rowval,
        }
    }
}

/// A frozen CSC pattern.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pattern {
    pub m: usize,
    pub n: usize,
    pub colptr: Vec<usize>,
    pub rowval: Vec<usize>,
}

impl Pattern {
    /// Index into `nzval` of `(row, col)`; panics if the entry is not in the pattern
    /// (a programming error: patterns are declared for every element at setup).
    #[must_use]
    pub fn index(&self, row: usize, col: usize) -> usize {
        let lo = self.colptr[col];
        let hi = self.colptr[col + 1];
        match self.rowval[lo..hi].binary_search(&row) {
            Ok(k) => lo + k,
            Err(_) => panic!("({row}, {col}) is not in the sparsity pattern"),
        }
    }

    /// Number of stored entries.
    #[must_use]
    pub fn nnz(&self) -> usize {
        self.rowval.len()
    }
}

/// Declares the upper triangle of the dense block over `dofs` (global indices).
pub fn add_upper_block(b: &mut PatternBuilder, dofs: &[usize]) {
    for &i in dofs {
        for &j in dofs {
            if i <= j {
                b.add(i, j);
            }
        }
    }
}

/// Precomputes the `nzval` indices of the upper triangle of the block over `dofs`,
/// row-major over local pairs `(a, b)` with `dofs[a] <= dofs[b]`; pairs below the diagonal
/// get `usize::MAX`.
#[must_use]
pub fn upper_block_indices(p: &Pattern, dofs: &[usize]) -> Vec<usize> {
    let mut out = Vec::with_capacity(dofs.len() * dofs.len());
    for &i in dofs {
        for &j in dofs {
            out.push(if i <= j { p.index(i, j) } else { usize::MAX });
        }
    }
    out
}

/// Adds the symmetric local matrix `k` (row-major, `d × d`) into `nz` using indices from
/// [`upper_block_indices`], scaled by `scale`.
pub fn scatter_upper(nz: &mut [f64], idx: &[usize], k: &[f64], scale: f64) {
    debug_assert_eq!(idx.len(), k.len());
    for (&i, &v) in idx.iter().zip(k) {
        if i != usize::MAX {
            nz[i] += scale * v;
        }
    }
}

/// The sub-matrix of `p` on the kept rows and columns, with the `nzval` index in `p` of each
/// of its entries (a gather map). `rows` and `cols` list the kept indices in increasing order;
/// the sub-matrix numbers them 0, 1, … in that order, so sorted columns stay sorted and an
/// upper triangle stays an upper triangle. `row_map` is scratch (length `p.m`).
#[must_use]
pub fn restrict(
    p: &Pattern,
    rows: &[usize],
    cols: &[usize],
    row_map: &mut Vec<usize>,
) -> (Pattern, Vec<usize>) {
    debug_assert!(rows.windows(2).all(|w| w[0] < w[1]) && cols.windows(2).all(|w| w[0] < w[1]));
    row_map.clear();
    row_map.resize(p.m, usize::MAX);
    for (new, &old) in rows.iter().enumerate() {
        row_map[old] = new;
    }
    let mut colptr = Vec::with_capacity(cols.len() + 1);
    let mut rowval = Vec::new();
    let mut gather = Vec::new();
    colptr.push(0);
    for &c in cols {
        for k in p.colptr[c]..p.colptr[c + 1] {
            let r = row_map[p.rowval[k]];
            if r != usize::MAX {
                rowval.push(r);
                gather.push(k);
            }
        }
        colptr.push(rowval.len());
    }
    (
        Pattern {
            m: rows.len(),
            n: cols.len(),
            colptr,
            rowval,
        },
        gather,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_indices_are_consistent() {
        let mut b = PatternBuilder::default();
        add_upper_block(&mut b, &[0, 2, 3]);
        add_upper_block(&mut b, &[3, 4]);
        let p = b.build(5, 5);
        assert_eq!(p.nnz(), 6 + 2);
        let idx = upper_block_indices(&p, &[0, 2, 3]);
        assert_eq!(idx[1], p.index(0, 2));
        assert_eq!(idx[3], usize::MAX);
        // Columns sorted, rows sorted within columns.
        for c in 0..5 {
            let r = &p.rowval[p.colptr[c]..p.colptr[c + 1]];
            assert!(r.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn restriction_keeps_the_entries_of_kept_rows_and_columns() {
        // Dense 4×4 upper triangle; keep rows and columns {0, 2, 3}.
        let mut b = PatternBuilder::default();
        add_upper_block(&mut b, &[0, 1, 2, 3]);
        let p = b.build(4, 4);
        let nz: Vec<f64> = (0..p.nnz()).map(|k| k as f64).collect();
        let mut scratch = Vec::new();
        let (q, gather) = restrict(&p, &[0, 2, 3], &[0, 2, 3], &mut scratch);
        assert_eq!((q.m, q.n, q.nnz()), (3, 3, 6));
        for c in 0..3 {
            for k in q.colptr[c]..q.colptr[c + 1] {
                let (r, old_r, old_c) = (q.rowval[k], [0, 2, 3][q.rowval[k]], [0, 2, 3][c]);
                assert!(r <= c, "still upper triangular");
                assert_eq!(nz[gather[k]], nz[p.index(old_r, old_c)]);
            }
        }
        // Keeping everything is the identity.
        let (full, g) = restrict(&p, &[0, 1, 2, 3], &[0, 1, 2, 3], &mut scratch);
        assert_eq!(full, p);
        assert_eq!(g, (0..p.nnz()).collect::<Vec<_>>());
    }
}
