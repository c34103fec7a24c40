//! Matrix preallocation: the distinct columns of every owned row, from the mesh graph
//! ([`preallocation`]) or from any list of (row, columns) ([`count_pattern`]).

use crate::dof::DofMap;
use crate::mesh::Mesh;

/// Exact preallocation from the mesh graph: for every owned row (global order within the rank), the
/// number of distinct columns inside / outside the rank's diagonal block. With `block_size` 2 the
/// counts are per 2x2 block row (mechanics-only scenes).
pub fn preallocation(
    mesh: &Mesh,
    dofs: &DofMap,
    tpfa: Option<&crate::physics::flow::Tpfa>,
    rank: usize,
    block_size: usize,
    extra_pairs: &[[i32; 2]],
) -> (Vec<i32>, Vec<i32>) {
    let has_u = dofs.fields.displacement;
    let has_p = dofs.fields.pressure;
    // Every (row, columns) the kernels may set.
    let each = |push: &mut dyn FnMut(i32, &[i32])| {
        for (c, t) in mesh.triangles.iter().enumerate() {
            let mut el = [0i32; 7];
            let mut m = 0;
            if has_u {
                for &v in t {
                    el[m] = dofs.u(v, 0);
                    el[m + 1] = dofs.u(v, 1);
                    m += 2;
                }
            }
            if has_p {
                el[m] = dofs.p(c as u32);
                m += 1;
            }
            for &r in &el[..m] {
                push(r, &el[..m]);
            }
        }
        if let Some(tp) = tpfa {
            for f in &tp.faces {
                let idx = [dofs.p(f.cells[0]), dofs.p(f.cells[1])];
                push(idx[0], &idx);
                push(idx[1], &idx);
            }
        }
        for g in dofs.extra_diagonal(rank) {
            push(g, &[g]);
        }
        for pair in extra_pairs {
            push(pair[0], pair);
            if pair[1] != pair[0] {
                push(pair[1], pair);
            }
        }
    };
    count_pattern(dofs.range(rank), dofs.global_size(), block_size, each)
}

/// Distinct columns per (block) row, in the diagonal block and outside it, for PETSc's
/// preallocation: `each` calls its argument with every (row, columns) the matrix may receive.
/// Rows outside `rows` (this rank's, which is also the diagonal block's column range) are
/// ignored; columns are below `ncols`. Two passes over `each` (count, then fill one CSR array)
/// and a marker per column instead of a sorted vector per row.
pub fn count_pattern(
    rows: (usize, usize),
    ncols: usize,
    block_size: usize,
    each: impl Fn(&mut dyn FnMut(i32, &[i32])),
) -> (Vec<i32>, Vec<i32>) {
    let (lo, hi) = rows;
    let n = hi - lo;
    let owned = |r: i32| r >= lo as i32 && r < hi as i32;
    // Columns per row as one CSR array (one allocation instead of one vector per row).
    let mut start = vec![0usize; n + 1];
    each(&mut |r, cs| {
        if owned(r) {
            start[r as usize - lo + 1] += cs.len();
        }
    });
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut cols = vec![0i32; start[n]];
    each(&mut |r, cs| {
        if owned(r) {
            let f = &mut fill[r as usize - lo];
            cols[*f..*f + cs.len()].copy_from_slice(cs);
            *f += cs.len();
        }
    });
    let nb = n / block_size;
    let mut d = vec![0i32; nb];
    let mut o = vec![0i32; nb];
    let (blo, bhi) = ((lo / block_size) as i32, (hi / block_size) as i32);
    // Distinct block columns of a block row: the last block row that counted each block column.
    let nbg = ncols.div_ceil(block_size);
    let mut counted_in = vec![u32::MAX; nbg];
    for br in 0..nb {
        let rows = start[br * block_size]..start[(br + 1) * block_size];
        for &c in &cols[rows] {
            let cb = c / block_size as i32;
            let seen = &mut counted_in[cb as usize];
            if *seen != br as u32 {
                *seen = br as u32;
                if cb >= blo && cb < bhi {
                    d[br] += 1;
                } else {
                    o[br] += 1;
                }
            }
        }
    }
    (d, o)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows 2..6 of an 8-column matrix (diagonal block: columns 2..6), with repeated columns,
    /// rows of another rank and, for block size 2, columns merged into blocks.
    #[test]
    fn count_pattern_counts_distinct_columns_inside_and_outside_the_diagonal_block() {
        let each = |push: &mut dyn FnMut(i32, &[i32])| {
            push(2, &[2, 3, 7]);
            push(2, &[3, 2, 0]);
            push(3, &[3]);
            push(4, &[1, 4, 5, 6]);
            push(5, &[5, 5, 5]);
            push(0, &[0, 1, 2]); // another rank's row
            push(7, &[7]);
        };
        let (d, o) = count_pattern((2, 6), 8, 1, each);
        assert_eq!(d, [2, 1, 2, 1]);
        assert_eq!(o, [2, 0, 2, 0]);
        // Blocks of two: block rows 1, 2 (rows 2-3, 4-5), block columns 0..4, diagonal 1..3.
        let (d, o) = count_pattern((2, 6), 8, 2, each);
        assert_eq!(d, [1, 1]);
        assert_eq!(o, [2, 2]);
    }
}
