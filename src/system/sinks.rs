//! The sinks the residual and Jacobian write into: [`VecSink`] and [`MatSink`] (PETSc vectors and
//! matrices, pattern passes, recorders implement them) and the [`DenseSink`] of tests and small
//! problems.

/// Receives additions to global vector rows (negative rows are ignored).
pub trait VecSink {
    fn add(&mut self, rows: &[i32], vals: &[f64]);

    /// Whether the sink takes the displacement rows. One that reads the flow rows alone (the
    /// terms of the mass balance, [`crate::solver::local_mass_balance`]) says no, and the residual
    /// then skips the mechanics: the element forces, tractions, fracture faces and point forces,
    /// most of its cost in a coupled scene. The flow rows are the same either way.
    fn takes_displacement_rows(&self) -> bool {
        true
    }
}

/// Receives additions of dense blocks (row-major) to a global matrix (negative indices are ignored).
pub trait MatSink {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]);

    /// Whether the sink reads the values of a call with these rows. One that takes the index
    /// arguments only (the passes that make a pattern), or keeps some rows as they are (the
    /// displacement rows of a coupled scene after its first assembly), says no, and a kernel may
    /// then skip computing those values and pass zeros of the right length instead, making the
    /// same calls.
    fn wants_values(&self, _rows: &[i32]) -> bool {
        true
    }

    /// Whether the sink takes a call with these rows at all. One that keeps those rows and makes
    /// nothing of the call (a direct assembly of the flow rows alone: the displacement rows of a
    /// coupled scene without contact) says no, and a kernel may then skip the call. The sinks
    /// that make a pattern or record calls take every call.
    fn wants_call(&self, _rows: &[i32]) -> bool {
        true
    }
}

/// A dense sink for tests and small problems.
#[derive(Clone, Debug)]
pub struct DenseSink {
    pub n: usize,
    pub data: Vec<f64>,
}

impl DenseSink {
    pub fn new_matrix(n: usize) -> DenseSink {
        DenseSink {
            n,
            data: vec![0.0; n * n],
        }
    }
    pub fn new_vector(n: usize) -> DenseSink {
        DenseSink {
            n,
            data: vec![0.0; n],
        }
    }
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.n + j]
    }
}

impl VecSink for DenseSink {
    fn add(&mut self, rows: &[i32], vals: &[f64]) {
        for (r, v) in rows.iter().zip(vals) {
            if *r >= 0 {
                self.data[*r as usize] += v;
            }
        }
    }
}

impl MatSink for DenseSink {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        for (a, r) in rows.iter().enumerate() {
            if *r < 0 {
                continue;
            }
            for (b, c) in cols.iter().enumerate() {
                if *c >= 0 {
                    self.data[*r as usize * self.n + *c as usize] += vals[a * cols.len() + b];
                }
            }
        }
    }
}
