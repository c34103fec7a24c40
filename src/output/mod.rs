//! Output: VTK XML files (.vtu, .pvtu, .pvd), run summaries (JSON), CSV tables and PNG line plots.
//!
//! - The formats (`vtu`, `pvd`, `csv`, `plot`, `summary`, `atomic`) know nothing of PETSc or MPI.
//! - `fields` gathers a state from the distributed vector into mesh-ordered arrays (collective).
//! - `snapshot` writes one output time of a run: on several ranks every rank writes its piece of
//!   the grid and rank 0 the .pvtu index, the fracture file (`fracture_vtu`), the line samples
//!   (`line_sample`) and the .pvd; all ranks agree on success (collective).
//!
//! `run_dir` makes a run own its output directory (lock, earlier results removed, status).
//!
//! Every file is written atomically (temporary file in the same directory, fsync, rename), so a
//! reader or a crashed run never sees a half-written file. A new output format goes here: a writer
//! of the format beside `vtu.rs`, called from `snapshot.rs`.

pub mod atomic;
pub mod csv;
pub mod fields;
pub mod fracture_vtu;
pub mod line_sample;
pub mod plot;
pub mod pvd;
pub mod run_dir;
pub mod snapshot;
pub mod summary;
pub mod vtu;

pub use atomic::{write_atomic, write_atomic_with};
pub use pvd::Pvd;
pub use summary::Summary;
pub use vtu::{read_vtu_arrays, write_pvtu, write_vtu, CellsRef, FieldData, VtuArray, VtuPiece};
