//! A scene on its partition, ready for the system: the split mesh of fracture mechanics, the
//! owners of fracture cells, the DOF numbering, and the data the solver set-up, the quantities and
//! the output read (initial state, elasticity matrix, exact solution).

use super::{Exact, Scene};
use crate::case::Case;
use crate::dof::{DofMap, Fields, PlateSpec};
use crate::error::{AppError, Reporter};
use crate::mesh::Mesh;
use crate::partition::Partition;
use crate::system::{FlowData, FractureMechanics, MechanicsData, System};

/// The discretized scene of one rank (today every rank holds the whole mesh; the partition says
/// what each owns).
pub struct Discretization<'m> {
    /// The mesh of the geometry, as meshed or read.
    pub geometry_mesh: &'m Mesh,
    /// With fracture mechanics, the split mesh (one node per copy of a fracture node, the same
    /// triangles): the mesh of the unknowns then.
    split_mesh: Option<Mesh>,
    /// The cell partition on [`Discretization::mesh`].
    pub part: Partition,
    pub dofs: DofMap,
    pub plates: Vec<PlateSpec>,
    /// Fracture cells as lines of [`Discretization::mesh`] (on the split mesh through the `+` copies).
    pub fracture_lines: Vec<[u32; 2]>,
    /// Aperture of each flow fracture cell (volume over length, m).
    pub fracture_apertures: Vec<f64>,
    /// Plane-strain elasticity matrix (with mechanics).
    pub d: Option<nalgebra::Matrix3<f64>>,
    /// Cell centres of the flow (with flow).
    pub centres: Option<Vec<[f64; 2]>>,
    /// Initial pressure (Pa).
    pub p0: f64,
    /// Biot coefficient of the coupling (0 without both mechanics and flow).
    pub biot: f64,
    /// Prescribed displacement per node component (with mechanics), and whether it follows the
    /// exact solution in time.
    pub dirichlet: Option<Vec<Option<f64>>>,
    pub dirichlet_exact: Vec<bool>,
    pub exact: Option<Exact>,
}

/// The physics data that the [`System`] takes over.
pub struct Physics {
    pub mech: Option<MechanicsData>,
    pub flow: Option<FlowData>,
    pub fmech: Option<FractureMechanics>,
}

impl<'m> Discretization<'m> {
    /// Discretizes `scene` of `case` on `mesh` and its partition `part`; prints the scene's notes.
    pub fn new(
        case: &Case,
        mesh: &'m Mesh,
        part: Partition,
        scene: Scene,
        rep: &Reporter,
    ) -> Result<(Discretization<'m>, Physics), AppError> {
        let nranks = part.num_ranks;
        let Scene {
            mut mech,
            mut flow,
            mut plates,
            plate_forces,
            exact,
            notes,
        } = scene;
        for n in &notes {
            rep.say(n);
        }
        // Fractures with mechanics: the displacement lives on the split mesh (one node per copy),
        // with the same triangles, so the cell partition carries over.
        let split = match (&mut mech, case.fractures.is_empty()) {
            (Some(m), false) => Some(
                crate::fracture::mechanics::build_split(case, mesh, m, &mut plates, flow.as_ref())
                    .map_err(AppError::Input)?,
            ),
            _ => None,
        };
        let (split_mesh, mut fmech, face_cell) = match split {
            Some(s) => {
                let first: Vec<u32> = s
                    .topo
                    .cells
                    .iter()
                    .map(|c| c.minus_cell.map_or(c.plus_cell, |m| m.min(c.plus_cell)))
                    .collect();
                (Some(s.mesh), Some(s.faces), first)
            }
            None => (None, None, Vec::new()),
        };
        let part = match &split_mesh {
            Some(sm) => Partition::from_cell_owner(sm, nranks, part.cell_owner.clone()),
            None => part,
        };
        if let Some(fm) = &mut fmech {
            // A fracture cell belongs to the owner of its lower-numbered neighbour (as in the flow).
            fm.owner = face_cell
                .iter()
                .map(|&c| part.cell_owner[c as usize])
                .collect();
        }
        // A fracture cell belongs to the owner of its first neighbouring triangle.
        let mut fracture_owner = Vec::new();
        if let Some(fr) = flow.as_mut().and_then(|f| f.fractures.as_mut()) {
            fracture_owner = fr
                .dfm
                .fracture_neighbours
                .iter()
                .map(|n| part.cell_owner[n[0] as usize])
                .collect();
            fr.owner = fracture_owner.clone();
        }
        let fields = Fields {
            displacement: case.physics.mechanics,
            pressure: case.physics.flow,
        };
        let dofs = DofMap::with_fractures(&part, fields, &plates, &fracture_owner);
        let fracture_lines = fracture_lines(fmech.as_ref(), flow.as_ref());
        let fracture_apertures = fracture_apertures(flow.as_ref());
        if let Some(m) = &mut mech {
            m.point_forces = plate_forces
                .iter()
                .enumerate()
                .map(|(k, &f)| (dofs.plate_dof(k), f))
                .collect();
        }
        let disc = Discretization {
            geometry_mesh: mesh,
            split_mesh,
            part,
            dofs,
            plates,
            fracture_lines,
            fracture_apertures,
            d: mech.as_ref().map(|m| m.d),
            centres: flow.as_ref().map(|f| f.tpfa.cell_centres.clone()),
            p0: case.flow.initial_pressure,
            biot: if case.physics.mechanics && case.physics.flow {
                case.material.biot_coefficient
            } else {
                0.0
            },
            dirichlet: mech.as_ref().map(|m| m.dirichlet.clone()),
            dirichlet_exact: mech
                .as_ref()
                .map(|m| m.dirichlet_exact.clone())
                .unwrap_or_default(),
            exact,
        };
        Ok((disc, Physics { mech, flow, fmech }))
    }

    /// The mesh of the unknowns: the split mesh with fracture mechanics, else the geometry's.
    pub fn mesh(&self) -> &Mesh {
        self.split_mesh.as_ref().unwrap_or(self.geometry_mesh)
    }

    /// The residual and Jacobian of `physics` on this rank's cells.
    pub fn system(&self, physics: Physics, rank: usize) -> System<'_> {
        let Physics { mech, flow, fmech } = physics;
        System::with_fracture_mechanics(
            self.mesh(),
            &self.dofs,
            &self.part,
            rank,
            mech,
            flow,
            fmech,
        )
    }
}

/// Fracture cells as lines: on the split mesh, through the `+` copies.
fn fracture_lines(fmech: Option<&FractureMechanics>, flow: Option<&FlowData>) -> Vec<[u32; 2]> {
    match fmech {
        Some(fm) => fm.faces.iter().map(|f| f[0]).collect(),
        None => flow
            .and_then(|f| f.fractures.as_ref())
            .map(|fr| fr.dfm.fracture_cells.iter().map(|c| c.0).collect())
            .unwrap_or_default(),
    }
}

/// The aperture of each flow fracture cell: its volume over its length.
fn fracture_apertures(flow: Option<&FlowData>) -> Vec<f64> {
    flow.and_then(|f| f.fractures.as_ref())
        .map(|fr| {
            fr.dfm
                .fracture_volume
                .iter()
                .zip(&fr.dfm.fracture_length)
                .map(|(v, l)| v / l)
                .collect()
        })
        .unwrap_or_default()
}
