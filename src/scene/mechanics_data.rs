//! The mechanics data of a scene: displacement conditions, rigid plates, tractions, body force.

use super::{part_of, Exact};
use crate::case::{Case, Value};
use crate::dof::PlateSpec;
use crate::mesh::Mesh;
use crate::physics::mechanics;
use crate::system::{BodyForce, MechanicsData};

/// The mechanics of `case` on `mesh`: its data, its rigid plates and the total force on each plate
/// (N/m, along its component).
pub fn mechanics_data(
    case: &Case,
    mesh: &Mesh,
    exact: Option<&Exact>,
) -> Result<(MechanicsData, Vec<PlateSpec>, Vec<f64>), String> {
    let src = case.source.display().to_string();
    let mat = &case.material;
    let part_of = |name: &str| part_of(mesh, &src, name);
    let mut plates = Vec::new();
    let mut plate_forces = Vec::new();
    let mut dirichlet = vec![None; 2 * mesh.num_nodes()];
    let mut dirichlet_exact = vec![false; 2 * mesh.num_nodes()];
    let mut tractions = Vec::new();
    for bc in &case.boundary {
        let pid = part_of(&bc.part)?;
        let edges: Vec<usize> = (0..mesh.boundary_edges.len())
            .filter(|&i| mesh.boundary_edges[i].part == pid)
            .collect();
        for (comp, val) in [(0usize, bc.ux), (1, bc.uy)] {
            match val {
                None => {}
                Some(Value::Plate) => {
                    let mut nodes: Vec<u32> = edges
                        .iter()
                        .flat_map(|&i| mesh.boundary_edges[i].nodes)
                        .collect();
                    nodes.sort_unstable();
                    nodes.dedup();
                    plates.push(PlateSpec { nodes, comp });
                    plate_forces.push(bc.plate_force.unwrap_or(0.0));
                }
                Some(v) => {
                    for &i in &edges {
                        for &n in &mesh.boundary_edges[i].nodes {
                            let x = mesh.points[n as usize];
                            let g = match v {
                                Value::Fixed(g) => g,
                                Value::Exact => match exact {
                                    Some(e) => e.displacement(x, 0.0)[comp],
                                    None => return Err(format!("{src}: part `{}` asks for the exact displacement but the case has no [exact]", bc.part)),
                                },
                                Value::Plate => unreachable!(),
                            };
                            dirichlet[2 * n as usize + comp] = Some(g);
                            dirichlet_exact[2 * n as usize + comp] = v == Value::Exact;
                        }
                    }
                }
            }
        }
        if let Some(t) = bc.traction {
            tractions.extend(edges.iter().map(|&i| (i, t)));
        }
    }
    // A plate component is a single unknown: it removes no rigid mode by itself, but the DOFs it
    // ties cannot also be prescribed.
    for pl in &plates {
        if let Some(&n) = pl
            .nodes
            .iter()
            .find(|&&n| dirichlet[2 * n as usize + pl.comp].is_some())
        {
            return Err(format!(
                "{src}: node at {:?} is on a rigid plate and has a prescribed displacement in the same component; drop one of the two conditions",
                mesh.points[n as usize]
            ));
        }
    }
    let constraints = dirichlet
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_some())
        .map(|(k, _)| (mesh.points[k / 2], k % 2));
    if plates.is_empty() {
        if let Some(mode) = mechanics::unconstrained_rigid_modes(constraints) {
            return Err(format!(
                "{src}: the displacement conditions leave a rigid-body motion free ({mode}), so the problem has no unique solution; prescribe ux and/or uy on enough boundary parts ([[boundary]] ux = 0.0 / uy = 0.0)"
            ));
        }
    }
    let d = mechanics::plane_strain_d(mat.young_modulus, mat.poisson_ratio);
    let constant = [
        mat.density * case.loads.gravity[0] + case.loads.body_force[0],
        mat.density * case.loads.gravity[1] + case.loads.body_force[1],
    ];
    let body_force = match exact {
        Some(Exact::Elastic(e)) => {
            let e = e.clone();
            BodyForce::Field(Box::new(move |x, _t| {
                let f = e.body_force(x);
                [f[0] + constant[0], f[1] + constant[1]]
            }))
        }
        Some(Exact::Poro(m)) => {
            let m = *m;
            BodyForce::Field(Box::new(move |x, t| {
                let f = m.body_force(x, t);
                [f[0] + constant[0], f[1] + constant[1]]
            }))
        }
        _ => BodyForce::Constant(constant),
    };
    let data = MechanicsData {
        d,
        body_force,
        tractions,
        dirichlet,
        dirichlet_exact,
        point_forces: Vec::new(),
    };
    Ok((data, plates, plate_forces))
}
