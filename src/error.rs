//! Why a run stops, and how its messages reach the user.
//!
//! Error policy: broken contracts panic; bad input, I/O and PETSc failures are an [`AppError`]
//! whose message names the file, the key or the mesh entity and the fix.

use crate::petsc;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// Bad input: the message names the file, key or mesh entity and the fix (exit code 2).
    #[error("{0}")]
    Input(String),
    /// The run could not go on (solver failure, I/O); exit code 1.
    #[error("{0}")]
    Run(String),
    /// SIGINT or SIGTERM stopped the run between two steps; exit code 128 + the signal.
    #[error("{msg}")]
    Interrupted { signal: i32, msg: String },
}

impl AppError {
    pub fn exit_code(&self) -> i32 {
        match self {
            AppError::Input(_) => 2,
            AppError::Run(_) => 1,
            AppError::Interrupted { signal, .. } => 128 + signal,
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

/// Every rank learns whether `res` failed on some rank; then all of them return the error of the
/// lowest failing rank (its message and its kind, so the same exit code), and rank 0 can print it
/// once. Call it where a stage may fail on some ranks only, before the next collective call:
/// without it the other ranks would wait in that call for ever. `stage` names the place for
/// [`FAULT_VAR`].
pub fn collective<T>(
    world: &SimpleCommunicator,
    stage: &str,
    res: Result<T, AppError>,
) -> Result<T, AppError> {
    let rank = world.rank();
    let res = match injected_fault(stage, rank) {
        Some(e) => res.and(Err(e)),
        None => res,
    };
    let mine = if res.is_err() { rank } else { i32::MAX };
    let mut first = i32::MAX;
    world.all_reduce_into(&mine, &mut first, SystemOperation::min());
    if first == i32::MAX {
        return res;
    }
    let (mut code, mut why) = match &res {
        Err(e) if rank == first => (e.exit_code(), e.to_string().into_bytes()),
        _ => (0, Vec::new()),
    };
    let mut len = why.len() as u64;
    let root = world.process_at_rank(first);
    root.broadcast_into(&mut code);
    root.broadcast_into(&mut len);
    why.resize(len as usize, 0);
    root.broadcast_into(&mut why[..]);
    let why = String::from_utf8_lossy(&why).into_owned();
    Err(match code {
        2 => AppError::Input(why),
        c if c > 128 => AppError::Interrupted {
            signal: c - 128,
            msg: why,
        },
        _ => AppError::Run(why),
    })
}

/// Environment variable for testing the error paths: `STAGE@RANK` makes [`collective`] fail at
/// `STAGE` on rank `RANK` (for example `mesh@1`), as a real error there would.
pub const FAULT_VAR: &str = "FRACPORO_FAULT";

/// The injected failure of `stage` on `rank`, if [`FAULT_VAR`] asks for one.
fn injected_fault(stage: &str, rank: i32) -> Option<AppError> {
    let spec = std::env::var(FAULT_VAR).ok()?;
    let (s, r) = spec.split_once('@')?;
    (s == stage && r.parse() == Ok(rank)).then(|| {
        AppError::Run(format!(
            "failure injected by {FAULT_VAR}={spec} at stage `{stage}` on rank {rank}"
        ))
    })
}
