//! The solution of one time as mesh-ordered arrays ([`Fieldset`]), gathered from the distributed
//! PETSc vector onto every rank (collective). Everything that reports a state (quantities,
//! errors, VTU, line samples) reads it from here.

use crate::dof::DofMap;
use crate::mesh::Mesh;
use crate::partition::Partition;
use crate::petsc::{self, Vector};
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The fields of the whole mesh at one time, on every rank (the mesh is replicated).
pub struct Fieldset {
    /// Displacement per node (empty without mechanics).
    pub u: Vec<[f64; 2]>,
    /// Pressure per cell (empty without flow).
    pub p: Vec<f64>,
    /// Plate displacements.
    pub plates: Vec<f64>,
    /// Pressure per fracture cell (empty without fractures).
    pub pf: Vec<f64>,
}

/// Gathers the distributed solution into mesh-ordered arrays on every rank.
pub fn gather_fields(
    world: &SimpleCommunicator,
    mesh: &Mesh,
    part: &Partition,
    dofs: &DofMap,
    rank: usize,
    x: &Vector,
) -> petsc::Result<Fieldset> {
    let lo = dofs.range(rank).0;
    let nn = mesh.num_nodes();
    let nc = mesh.num_cells();
    let has_u = dofs.fields.displacement;
    let has_p = dofs.fields.pressure;
    let np = dofs.num_plates();
    let len = if has_u { 2 * nn + np } else { 0 } + if has_p { nc } else { 0 };
    let mut local = vec![0.0; len];
    {
        let xv = x.view()?;
        if has_u {
            for v in part.owned_nodes(rank) {
                for c in 0..2 {
                    let g = dofs.u(v, c) as usize;
                    if g >= lo && g < lo + xv.len() {
                        local[2 * v as usize + c] = xv[g - lo];
                    }
                }
            }
            // Tied components read the plate DOF: fill them from the plate (owned by rank 0).
            if rank == 0 {
                for k in 0..np {
                    local[2 * nn + k] = xv[dofs.plate_dof(k) as usize - lo];
                }
            }
        }
        if has_p {
            let off = if has_u { 2 * nn + np } else { 0 };
            for c in part.owned_cells(rank) {
                local[off + c as usize] = xv[dofs.p(c) as usize - lo];
            }
        }
    }
    let mut all = vec![0.0; len];
    world.all_reduce_into(&local[..], &mut all[..], SystemOperation::sum());
    let nf = dofs.num_fracture_dofs();
    let mut pf = vec![0.0; nf];
    if nf > 0 {
        let xv = x.view()?;
        let mut local_pf = vec![0.0; nf];
        for (f, v) in local_pf.iter_mut().enumerate() {
            let g = dofs.pf(f as u32) as usize;
            if g >= lo && g < lo + xv.len() {
                *v = xv[g - lo];
            }
        }
        drop(xv);
        world.all_reduce_into(&local_pf[..], &mut pf[..], SystemOperation::sum());
    }
    let mut fs = Fieldset {
        u: Vec::new(),
        p: Vec::new(),
        plates: Vec::new(),
        pf,
    };
    if has_u {
        fs.plates = all[2 * nn..2 * nn + np].to_vec();
        fs.u = (0..nn).map(|v| [all[2 * v], all[2 * v + 1]]).collect();
        // Nodes whose component is a plate DOF got 0 above (the node row is not owned): fix them.
        for k in 0..np {
            let g = dofs.plate_dof(k);
            for v in 0..nn {
                for c in 0..2 {
                    if dofs.u(v as u32, c) == g {
                        fs.u[v][c] = fs.plates[k];
                    }
                }
            }
        }
        if has_p {
            fs.p = all[2 * nn + np..].to_vec();
        }
    } else if has_p {
        fs.p = all;
    }
    Ok(fs)
}
