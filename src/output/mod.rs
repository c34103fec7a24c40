//! Output: VTK XML files (.vtu, .pvd), run summaries (JSON), CSV tables and PNG line plots.
//!
//! Nothing here knows about PETSc or MPI: the caller decides which rank writes what (on several
//! ranks every rank writes its piece of the grid and rank 0 the .pvtu index, the fracture file and
//! the .pvd). Every file is written atomically (temporary file in the same directory, fsync,
//! rename), so a reader or a crashed run never sees a half-written file.

pub mod atomic;
pub mod csv;
pub mod plot;
pub mod pvd;
pub mod summary;
pub mod vtu;

pub use atomic::{write_atomic, write_atomic_with};
pub use pvd::Pvd;
pub use summary::Summary;
pub use vtu::{read_vtu_arrays, write_pvtu, write_vtu, CellsRef, FieldData, VtuArray, VtuPiece};
