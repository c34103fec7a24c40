//! Discrete residual and Jacobian of one rank, written through sink traits so they run (and are
//! tested against finite differences) without PETSc. Residual and Jacobian mirror each other term
//! by term: each physics file holds both halves of its terms, and [`System::residual`] and
//! [`System::jacobian`] call them in the same order.
//!
//! - `mechanics.rs`: P1 plane strain (element forces, tractions, point forces, Biot blocks);
//! - `flow.rs`: matrix flow (TPFA accumulation, fluxes, boundary, wells, source, stabilization);
//! - `fracture_flow.rs`: the fracture cells of the discrete fracture model;
//! - `fracture_mechanics.rs`: the split-node fracture faces (pressure, springs, contact);
//! - `aperture.rs`: the dependence of the fracture flow on the opening (cubic law, volume change);
//! - `layout.rs`: what a rank evaluates, and the local (ghosted) layout of the values it reads;
//! - `loads.rs`: the field loads, computed once per time;
//! - `sinks.rs` and `pattern.rs`: where the values go, and the matrix preallocation.
//!
//! Each rank evaluates only the cells it owns (on the replicated mesh), adding into global rows
//! (possibly owned by other ranks).

mod aperture;
mod flow;
mod fracture_flow;
mod fracture_mechanics;
mod layout;
mod loads;
mod mechanics;
mod pattern;
mod sinks;
#[cfg(test)]
mod tests;

pub use aperture::{ApertureCoupling, ConnLaw};
pub use flow::{FlowData, ScalarField, WellData, WellKind};
pub use fracture_flow::FractureFlow;
pub use fracture_mechanics::FractureMechanics;
pub use layout::LocalLayout;
pub use mechanics::{BodyForce, MechanicsData};
pub use pattern::{count_pattern, preallocation};
pub use sinks::{DenseSink, MatSink, VecSink};

use crate::dof::DofMap;
use crate::mesh::Mesh;
use loads::FieldLoads;

/// The discrete system of one rank: residual and Jacobian of the owned cells/faces, written into
/// global rows. Values come in a local (ghosted) array laid out by [`LocalLayout`].
pub struct System<'a> {
    pub mesh: &'a Mesh,
    pub dofs: &'a DofMap,
    pub mech: Option<MechanicsData>,
    pub flow: Option<FlowData>,
    /// Cells this rank evaluates (owned).
    pub cells: Vec<u32>,
    /// Interior TPFA faces this rank evaluates (those whose first cell it owns).
    pub faces: Vec<u32>,
    /// Boundary faces this rank evaluates (those of its cells).
    pub boundary_faces: Vec<u32>,
    /// Boundary edges with tractions that this rank evaluates.
    tractions: Vec<(usize, [f64; 2])>,
    /// Fracture cells, DFM connections and prescribed fracture ends this rank evaluates.
    pub fracture_cells: Vec<u32>,
    pub fracture_connections: Vec<u32>,
    pub fracture_boundary: Vec<u32>,
    /// Split-node fracture mechanics, and the fracture cells whose faces this rank evaluates.
    pub fmech: Option<FractureMechanics>,
    pub fracture_faces: Vec<u32>,
    pub layout: LocalLayout,
    /// Owned global DOF range.
    pub range: (usize, usize),
    /// Field loads of `cells` at the time of the last residual ([`FieldLoads`]).
    loads: std::sync::Mutex<FieldLoads>,
}

/// A scalar evaluation problem a callback reports instead of panicking (NaN input, bad kernel data).
#[derive(Debug, Clone)]
pub struct DomainError(pub String);

fn dom(e: crate::physics::flow::FlowError) -> DomainError {
    DomainError(e.to_string())
}

/// Time-step data for one evaluation.
#[derive(Clone, Copy, Debug)]
pub struct StepInfo {
    /// Step length (s); 0 for the undrained response to a load applied at t = 0.
    pub dt: f64,
    /// Time at the end of the step (s), where time-dependent loads are evaluated.
    pub time: f64,
}

impl System<'_> {
    /// Residual at `x` (local layout) for a step from `x_old` of length `step.dt`. Dirichlet u rows are
    /// skipped (the caller sets them to u - g).
    pub fn residual(
        &self,
        x: &[f64],
        x_old: &[f64],
        step: StepInfo,
        sink: &mut dyn VecSink,
    ) -> Result<(), DomainError> {
        let mut guard = self
            .loads
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let loads = &mut *guard;
        let mech = self
            .mech
            .as_ref()
            .filter(|_| sink.takes_displacement_rows());
        if let Some(m) = mech {
            self.mechanics_residual(m, x, step, loads, sink);
        }
        if let Some(f) = &self.flow {
            self.flow_residual(f, x, x_old, step, loads, sink)?;
        }
        self.fracture_flow_residual(x, x_old, step, sink)?;
        let Some(m) = mech else { return Ok(()) };
        self.face_residual(x, sink);
        self.point_force_residual(m, sink);
        Ok(())
    }

    /// Jacobian d(residual)/dx for a step of length `step.dt`, mirroring [`System::residual`] term by
    /// term. Dirichlet u rows and columns are dropped (the caller adds a unit diagonal).
    pub fn jacobian(&self, x: &[f64], step: StepInfo, sink: &mut dyn MatSink) {
        if let Some(m) = &self.mech {
            self.mechanics_jacobian(m, sink);
        }
        if let Some(f) = &self.flow {
            self.flow_jacobian(f, step, sink);
        }
        self.fracture_flow_jacobian(x, step, sink);
        self.face_jacobian(x, sink);
        self.aperture_jacobian(x, step, sink);
    }

    /// Whether the scene has both mechanics and flow (the Biot terms couple them).
    fn coupled(&self) -> bool {
        self.mech.is_some() && self.flow.is_some()
    }

    /// Whether the Jacobian's displacement rows (u-u and u-p blocks) are the same at every step
    /// length and in every state: in a coupled scene without contact. Only the flow rows depend
    /// on dt (backward Euler on the mass balance, quasi-static mechanics), and without contact the
    /// displacement rows are linear (the cubic law enters the flow rows). Tested:
    /// `tests::displacement_rows_do_not_depend_on_the_step`,
    /// `fracture::mechanics::tests::displacement_block_depends_on_the_state_only_through_contact`.
    pub fn displacement_rows_constant(&self) -> bool {
        self.mech.is_some() && self.flow.is_some() && !self.has_contact()
    }

    /// Whether some fracture face has penalty contact (nonlinear in the displacements).
    pub fn has_contact(&self) -> bool {
        self.fmech
            .as_ref()
            .is_some_and(|fm| fm.law.iter().any(|l| l.contact > 0.0))
    }
}
