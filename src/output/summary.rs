//! Run summary written as pretty JSON (atomically). Maps are `BTreeMap`s so keys come out in a
//! deterministic (sorted) order. Empty `errors` and `error_history` are omitted.
//!
//! Note: JSON has no NaN/inf; serde_json writes non-finite numbers as `null`, which does not
//! read back into an `f64`. Record a failure in `status` rather than storing NaN.

use super::atomic::write_atomic;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io;
use std::path::Path;

/// Wall-time keys the driver is expected to fill (seconds).
pub const WALL_TIME_KEYS: [&str; 8] = [
    "total",
    "mesh",
    "partition",
    "setup",
    "assembly",
    "preconditioner_setup",
    "solve",
    "output",
];

/// Errors at one time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct ErrorRecord {
    pub time: f64,
    pub errors: BTreeMap<String, f64>,
}

/// Mesh statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct MeshInfo {
    pub cells: u64,
    pub nodes: u64,
    pub min_angle_deg: f64,
    pub h_max: f64,
}

/// Solver configuration and outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SolverInfo {
    /// Recipe name per solver role, e.g. {"coupled": "fieldsplit_schur", "mechanics": "gamg"}.
    #[serde(default)]
    pub recipes: BTreeMap<String, String>,
    /// PETSc options files used, in the order they were read.
    #[serde(default)]
    pub options_files: Vec<String>,
    /// Converged-reason strings (e.g. one per step, or per solve), as reported by PETSc.
    #[serde(default)]
    pub converged_reasons: Vec<String>,
}

/// The summary of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Summary {
    pub case: String,
    pub title: String,
    /// Field name -> number of global degrees of freedom, e.g. {"u": 1234, "p": 617}.
    pub dofs: BTreeMap<String, u64>,
    pub ranks: u32,
    pub steps: u64,
    /// Totals over the run.
    pub newton_iterations: u64,
    pub krylov_iterations: u64,
    pub newton_per_step: Vec<u64>,
    pub krylov_per_step: Vec<u64>,
    /// Seconds per phase; see [`WALL_TIME_KEYS`].
    pub wall_time_s: BTreeMap<String, f64>,
    /// Quantities of interest.
    pub qoi: BTreeMap<String, f64>,
    /// Final errors against a reference solution (omitted when empty).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub errors: BTreeMap<String, f64>,
    /// Errors over time (omitted when empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub error_history: Vec<ErrorRecord>,
    /// Quantities of interest over time (omitted when empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub qoi_history: Vec<ErrorRecord>,
    /// Number of Jacobian assemblies over the run (a linear scene with a constant step: 1 per distinct step length).
    #[serde(default)]
    pub jacobian_assemblies: u64,
    /// Accepted step lengths (s) in order, sub-steps after cuts included (the undrained step at
    /// t = 0 is not listed); empty for a static solve.
    #[serde(default)]
    pub dt_history: Vec<f64>,
    /// Failed attempts that were cut (and retried, unless the run stopped).
    #[serde(default)]
    pub step_cuts: u64,
    /// Newton and Krylov iterations spent in the failed attempts (not in the totals above).
    #[serde(default)]
    pub failed_newton_iterations: u64,
    #[serde(default)]
    pub failed_krylov_iterations: u64,
    pub mesh: MeshInfo,
    pub solver: SolverInfo,
    /// "ok", or the message of the failure.
    pub status: String,
}

impl Summary {
    /// A summary with `status = "ok"` and the wall-time keys present with 0 s.
    pub fn new(case: &str, title: &str) -> Self {
        Summary {
            case: case.to_string(),
            title: title.to_string(),
            wall_time_s: WALL_TIME_KEYS
                .iter()
                .map(|k| (k.to_string(), 0.0))
                .collect(),
            status: "ok".to_string(),
            ..Default::default()
        }
    }

    /// Appends one step's iteration counts and updates the totals and `steps`.
    pub fn record_step(&mut self, newton: u64, krylov: u64) {
        self.newton_per_step.push(newton);
        self.krylov_per_step.push(krylov);
        self.newton_iterations += newton;
        self.krylov_iterations += krylov;
        self.steps = self.newton_per_step.len() as u64;
    }

    /// Adds `seconds` to the wall-time entry `key`.
    pub fn add_time(&mut self, key: &str, seconds: f64) {
        *self.wall_time_s.entry(key.to_string()).or_insert(0.0) += seconds;
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("Summary serializes")
    }

    /// Writes the pretty JSON (with a trailing newline) to `path` atomically.
    pub fn write(&self, path: &Path) -> io::Result<()> {
        let mut s = self.to_json();
        s.push('\n');
        write_atomic(path, s.as_bytes())
    }

    /// Reads a summary back.
    pub fn read(path: &Path) -> io::Result<Summary> {
        let text = std::fs::read_to_string(path)?;
        serde_json::from_str(&text).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
    }
}
