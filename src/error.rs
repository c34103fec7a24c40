//! Why a run stops, and how its messages reach the user.
//!
//! Error policy: broken contracts panic; bad input, I/O and PETSc failures are an [`AppError`]
//! whose message names the file, the key or the mesh entity and the fix.

use crate::petsc;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// Bad input: the message names the file, key or mesh entity and the fix (exit code 2).
    #[error("{0}")]
    Input(String),
    /// The run could not go on (solver failure, I/O); exit code 1.
    #[error("{0}")]
    Run(String),
}

impl AppError {
    pub fn exit_code(&self) -> i32 {
        match self {
            AppError::Input(_) => 2,
            AppError::Run(_) => 1,
        }
    }
}

impl From<petsc::PetscError> for AppError {
    fn from(e: petsc::PetscError) -> Self {
        AppError::Run(e.to_string())
    }
}

/// Prints on rank 0 only.
pub struct Reporter {
    pub rank0: bool,
    pub terminal: bool,
}

impl Reporter {
    pub fn say(&self, msg: &str) {
        if self.rank0 {
            println!("{msg}");
        }
    }
    pub fn progress(&self, msg: &str) {
        if self.rank0 && self.terminal {
            eprintln!("{msg}");
        }
    }
}
