//! An orthonormal basis of the span of rows added one by one (modified Gram-Schmidt, twice), and
//! its orthogonal complement: the rank and null space of a small constraint matrix without
//! storing its rows.

/// Relative size below which the part of a row outside the current span counts as zero.
const DEPENDENT: f64 = 1e-9;

/// The span of the rows added so far, in `R^n`.
#[derive(Debug, Clone)]
pub struct RowSpace {
    n: usize,
    basis: Vec<Vec<f64>>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `r` minus its projection on the orthonormal `basis` (twice, for round-off).
fn orthogonalize(basis: &[Vec<f64>], r: &mut [f64]) {
    for _ in 0..2 {
        for b in basis {
            let d = dot(b, r);
            r.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
        }
    }
}

impl RowSpace {
    pub fn new(n: usize) -> RowSpace {
        RowSpace {
            n,
            basis: Vec::new(),
        }
    }
    pub fn dim(&self) -> usize {
        self.n
    }
    pub fn rank(&self) -> usize {
        self.basis.len()
    }
    /// Whether the span is the whole space (no row can add anything).
    pub fn full(&self) -> bool {
        self.basis.len() == self.n
    }
    /// Adds a row given as `(column, value)` pairs (repeated columns add up); returns whether it
    /// enlarged the span (a part outside it above [`DEPENDENT`] times its own norm).
    pub fn add(&mut self, row: &[(usize, f64)]) -> bool {
        self.add_above(row, 0.0)
    }
    /// [`RowSpace::add`], and the part outside the span must also exceed `floor` (absolute): for
    /// rows that are pieces of unit vectors, whose round-off is not a direction.
    pub fn add_above(&mut self, row: &[(usize, f64)], floor: f64) -> bool {
        if self.full() {
            return false;
        }
        let mut r = vec![0.0; self.n];
        for &(j, v) in row {
            r[j] += v;
        }
        let norm0 = dot(&r, &r).sqrt();
        if norm0 == 0.0 || norm0.is_nan() {
            return false;
        }
        orthogonalize(&self.basis, &mut r);
        let norm = dot(&r, &r).sqrt();
        if norm <= (DEPENDENT * norm0).max(floor) {
            return false;
        }
        r.iter_mut().for_each(|x| *x /= norm);
        self.basis.push(r);
        true
    }
    /// The orthonormal basis of the span.
    pub fn basis(&self) -> &[Vec<f64>] {
        &self.basis
    }
    /// An orthonormal basis of the orthogonal complement (the null space of the rows), built from
    /// the unit vectors in order.
    pub fn complement(&self) -> Vec<Vec<f64>> {
        let mut all = self.basis.clone();
        let mut null = Vec::new();
        for i in 0..self.n {
            if all.len() == self.n {
                break;
            }
            let mut e = vec![0.0; self.n];
            e[i] = 1.0;
            orthogonalize(&all, &mut e);
            let norm = dot(&e, &e).sqrt();
            if norm > 1e-6 {
                e.iter_mut().for_each(|x| *x /= norm);
                all.push(e.clone());
                null.push(e);
            }
        }
        null
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rank_and_complement_of_dependent_rows() {
        let mut s = RowSpace::new(3);
        assert!(s.add(&[(0, 1.0), (1, 1.0)]));
        assert!(!s.add(&[(0, 2.0), (1, 2.0)]));
        assert!(!s.add(&[]));
        assert!(s.add(&[(2, 1.0)]));
        assert_eq!(s.rank(), 2);
        let null = s.complement();
        assert_eq!(null.len(), 1);
        // The complement is (1, -1, 0) / sqrt 2 up to sign.
        assert!((null[0][0] + null[0][1]).abs() < 1e-12 && null[0][2].abs() < 1e-12);
        assert!((null[0][0].abs() - 0.5f64.sqrt()).abs() < 1e-12);
        assert!(s.add(&[(0, 1.0), (0, 1e-3)]));
        assert!(s.full() && s.complement().is_empty());
    }

    #[test]
    fn a_nearly_parallel_row_still_counts_above_the_threshold() {
        let mut s = RowSpace::new(2);
        s.add(&[(0, 1.0), (1, 1.0)]);
        assert!(s.add(&[(0, 1.0), (1, 1.0 + 1e-6)]));
        let mut t = RowSpace::new(2);
        t.add(&[(0, 1.0), (1, 1.0)]);
        assert!(!t.add(&[(0, 1.0), (1, 1.0 + 1e-13)]));
    }
}
