//! Single-phase flow in the rock matrix: two-point flux (TPFA) finite volumes on triangles.
//!
//! Pure kernels (no PETSc, no MPI), see `docs/formulation.md` section 5. The residual of matrix
//! cell i for a backward-Euler step of length Δt is
//!
//! ```text
//! R_i = |Ω_i| [ (p_i − p_iⁿ)/M + b (εv_i − εv_iⁿ) ]                     (accumulation)
//!     + Δt Σ_j λ T_ij (p_i − p_j − ρ_f g·(x_i − x_j))                     (face fluxes, out of i)
//!     + Δt Σ_boundary (outflow through Dirichlet / prescribed-flux edges)
//!     − Δt Q_i                                                           (wells, injection > 0)
//! ```
//!
//! Sign convention used by every flux kernel here: a kernel returns the volumetric rate **out of**
//! the cell it is called for, per metre of out-of-plane thickness (m³/s per m = m²/s), together
//! with its derivatives. The assembler multiplies by Δt and adds it to the residual.
//!
//! * [`tpfa`]: cell centres, transmissibilities, boundary half-transmissibilities;
//! * [`kernels`]: accumulation, face flux, boundary fluxes;
//! * [`wells`]: well location, rate control, bottom-hole-pressure control (Peaceman);
//! * [`poro`]: Biot modulus and Biot coefficient helpers with validation.

pub mod dfm;
pub mod kernels;
pub mod poro;
pub mod tpfa;
pub mod wells;

pub use kernels::{
    accumulation, accumulation_parts, boundary_pressure_flux, face_flux, prescribed_boundary_flux,
    rate_well_flux,
};
pub use poro::{
    biot_coefficient_from_moduli, check_biot_compatibility, inv_biot_modulus,
    BIOT_COMPATIBILITY_TOLERANCE,
};
pub use tpfa::{
    build_tpfa, build_tpfa_with, CellCentre, Tpfa, TpfaBoundaryFace, TpfaFace, TpfaOptions,
    DEFAULT_DISTANCE_FLOOR_FRACTION,
};
pub use wells::{bhp_well_flux, locate_cell, peaceman_equivalent_radius, peaceman_well_index};

use crate::mesh::{CellId, NodeId};

/// Bad input to the flow kernels or the TPFA builder. Every message names what was wrong and,
/// where there is one, the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlowError {
    /// A scalar parameter is out of its admissible range.
    #[error("flow parameter `{name}` = {value:e} is invalid: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// A triangle with non-positive or non-finite area (clockwise or collapsed).
    #[error(
        "cell {cell} has area {area:e} m^2: triangles must be counter-clockwise with positive area"
    )]
    DegenerateCell { cell: CellId, area: f64 },
    /// The permeability tensor of a cell is not symmetric positive definite and finite.
    #[error("permeability of cell {cell} is {tensor:?} m^2: {reason}")]
    InvalidPermeability {
        cell: CellId,
        tensor: [[f64; 2]; 2],
        reason: &'static str,
    },
    /// An edge shared by more than two triangles.
    #[error("edge {nodes:?} is shared by {count} triangles: the mesh is not a manifold")]
    NonManifoldEdge { nodes: [NodeId; 2], count: usize },
    /// An edge with one triangle that the mesh does not list among its boundary edges.
    #[error("edge {nodes:?} of cell {cell} has no neighbour but is not in Mesh::boundary_edges")]
    MissingBoundaryEdge { nodes: [NodeId; 2], cell: CellId },
    /// A listed boundary edge that is not an edge with exactly one triangle, or whose data disagree.
    #[error("boundary edge {nodes:?} (cell {cell}, part {part}) is not a one-sided edge of that cell, or its part id is unknown")]
    BadBoundaryEdge {
        nodes: [NodeId; 2],
        cell: CellId,
        part: u32,
    },
    /// Two neighbouring circumcentres in the wrong order along the face normal.
    #[error("cells {cells:?} across edge {nodes:?}: circumcentre distance along the face normal is {distance:e} m < 0, the mesh is not Delaunay (flip the edge, or set `cell_centre = \"centroid\"` under [flow])")]
    NotDelaunay {
        cells: [CellId; 2],
        nodes: [NodeId; 2],
        distance: f64,
    },
    /// A centroid-based half transmissibility came out non-positive (strong anisotropy on a mesh
    /// that is far from K-orthogonal).
    #[error("half transmissibility of cell {cell} at edge {nodes:?} is {value:e} m^2 <= 0: the mesh is too far from K-orthogonal for TPFA with this permeability")]
    NonPositiveHalfTransmissibility {
        cell: CellId,
        nodes: [NodeId; 2],
        value: f64,
    },
    /// A well point that lies in no triangle.
    #[error("well point {point:?} lies outside the mesh")]
    WellOutsideMesh { point: [f64; 2] },
    /// The Peaceman equivalent radius does not exceed the well radius.
    #[error("Peaceman equivalent radius {equivalent_radius:e} m does not exceed the well radius {well_radius:e} m: coarsen the mesh around the well or reduce the well radius")]
    WellRadiusTooLarge {
        equivalent_radius: f64,
        well_radius: f64,
    },
    /// A well cell with no connection that could carry flow (all its edges no-flow).
    #[error(
        "well cell {cell} has no transmissible connection: cannot compute an equivalent radius"
    )]
    IsolatedWellCell { cell: CellId },
    /// Poroelastic constants that contradict each other.
    #[error("incompatible poroelastic data: {reason} (biot_coefficient = {biot_coefficient}, porosity = {porosity}, drained_bulk_modulus = {drained_bulk_modulus:e} Pa, grain_bulk_modulus = {grain_bulk_modulus:?} Pa)")]
    IncompatiblePoroelastic {
        reason: &'static str,
        biot_coefficient: f64,
        porosity: f64,
        drained_bulk_modulus: f64,
        grain_bulk_modulus: Option<f64>,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, FlowError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(FlowError::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Checks that `value` is finite and non-negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, FlowError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(FlowError::InvalidParameter {
            name,
            value,
            reason: "must be finite and >= 0",
        })
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, FlowError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(FlowError::InvalidParameter {
            name,
            value,
            reason: "must be finite",
        })
    }
}
