//! Pure physics kernels: no PETSc, no MPI. Values and derivatives come in pairs.

pub mod flow;
pub mod interface;
pub mod mechanics;
pub mod quadrature;
