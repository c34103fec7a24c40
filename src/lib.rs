//! fracporo: coupled single-phase flow and poroelastic deformation in fractured rock.
//!
//! See ARCHITECTURE.md for the layout. Modules lower in this list never import modules higher up
//! except through the documented interfaces: `physics` and `mesh` know nothing of PETSc or MPI.
#![deny(unsafe_code)]

pub mod analytic;
pub mod app;
pub mod bench;
pub mod case;
pub mod dof;
pub mod error;
pub mod fracture;
pub mod geometry;
pub mod mesh;
pub mod output;
pub mod partition;
pub mod petsc;
pub mod physics;
pub mod quantities;
pub mod resources;
pub mod scene;
pub mod singular;
pub mod solver;
pub mod stepping;
pub mod system;
pub mod validation;
