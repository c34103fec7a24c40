//! From a case with fractures and mechanics to the split-node scene: the topology, the split mesh,
//! the face data of [`crate::system::FractureMechanics`], the mechanics boundary data moved to node
//! copies, and the check that no piece of the body is cut loose.

use super::{build, cut_pieces, split_mesh, FractureTopology};
use crate::case::{Case, FracturePermeability};
use crate::dof::PlateSpec;
use crate::mesh::Mesh;
use crate::physics::interface::{FaceGeometry, FaceLaw};
use crate::physics::mechanics;
use crate::system::{ApertureCoupling, ConnLaw, FlowData, FractureMechanics, MechanicsData};

/// The split-node part of a scene.
pub struct SplitScene {
    pub topo: FractureTopology,
    /// The mesh of the displacement field (one node per copy).
    pub mesh: Mesh,
    /// Face data; `owner` is empty (set once the partition is known).
    pub faces: FractureMechanics,
}

/// Builds the split-node scene of `case` on `mesh` (the conforming mesh whose `constraint_edges`
/// are the fracture cells), and moves the node-based mechanics data (`mech`, `plates`) to the node
/// copies. `flow` is the scene's flow data (coupled scenes), whose DFM gives the connections.
pub fn build_split(
    case: &Case,
    mesh: &Mesh,
    mech: &mut MechanicsData,
    plates: &mut [PlateSpec],
    flow: Option<&FlowData>,
) -> Result<SplitScene, String> {
    let src = case.source.display().to_string();
    let edges = mesh.constraint_edges.clone();
    let topo = build(mesh, &edges).map_err(|e| format!("{src}: [[fracture]]: {e}"))?;
    let seg_frac = crate::scene::segment_fractures(case);
    let frac_of = |k: usize| &case.fractures[seg_frac[edges[k].1 as usize]];
    let p0 = case.flow.initial_pressure;

    let nf = topo.cells.len();
    let geometry: Vec<FaceGeometry> = topo
        .cells
        .iter()
        .map(|c| FaceGeometry {
            normal: c.normal,
            length: c.length,
        })
        .collect();
    let law: Vec<FaceLaw> = (0..nf)
        .map(|k| {
            let f = frac_of(k);
            FaceLaw {
                kn: f.normal_stiffness,
                ks: f.shear_stiffness,
                biot: f.biot_coefficient,
                aperture: f.aperture,
                contact: f.contact_stiffness,
            }
        })
        .collect();
    let prescribed = if flow.is_none() {
        (0..nf)
            .map(|k| frac_of(k).pressure.map(|p| p - p0).unwrap_or(0.0))
            .collect()
    } else {
        Vec::new()
    };

    // Pieces cut loose: no displacement condition and no normal stiffness on any of their faces.
    let pieces = cut_pieces(mesh, &topo);
    if pieces.len() > 1 && plates.is_empty() {
        let mut piece_of = vec![0usize; mesh.num_cells()];
        for (i, p) in pieces.iter().enumerate() {
            for &c in p {
                piece_of[c as usize] = i;
            }
        }
        for (i, p) in pieces.iter().enumerate() {
            let mut nodes: Vec<u32> = p.iter().flat_map(|&c| mesh.triangles[c as usize]).collect();
            nodes.sort_unstable();
            nodes.dedup();
            let dir = &mech.dirichlet;
            let constraints = nodes.iter().flat_map(|&v| {
                (0..2)
                    .filter(move |&c| dir[2 * v as usize + c].is_some())
                    .map(move |c| (mesh.points[v as usize], c))
            });
            let Some(mode) = mechanics::unconstrained_rigid_modes(constraints) else {
                continue;
            };
            let bounding: Vec<usize> = (0..nf)
                .filter(|&k| {
                    let c = &topo.cells[k];
                    piece_of[c.plus_cell as usize] == i
                        || c.minus_cell.is_some_and(|m| piece_of[m as usize] == i)
                })
                .collect();
            if bounding.iter().all(|&k| law[k].kn == 0.0) {
                let mut names: Vec<&str> =
                    bounding.iter().map(|&k| frac_of(k).name.as_str()).collect();
                names.sort_unstable();
                names.dedup();
                let area_centroid = p.iter().fold([0.0, 0.0, 0.0], |a, &c| {
                    let x = mesh.cell_coords(c);
                    let ar = crate::geometry::signed_area(x[0], x[1], x[2]).abs();
                    let g = crate::geometry::centroid(&x);
                    [a[0] + ar, a[1] + ar * g[0], a[2] + ar * g[1]]
                });
                return Err(format!(
                    "{src}: the fractures cut the body into {} pieces and piece {} ({} triangles around ({:.4}, {:.4}), bounded by fracture(s) {}) has no displacement condition and only faces with normal_stiffness = 0, so it can move freely ({mode}); give those fractures a normal_stiffness > 0, or prescribe a displacement on a boundary part of that piece",
                    pieces.len(),
                    i + 1,
                    p.len(),
                    area_centroid[1] / area_centroid[0],
                    area_centroid[2] / area_centroid[0],
                    names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
    }

    // Node data to copies: every copy of a node inherits its conditions.
    let ncopies = topo.num_copies();
    let mut dirichlet = vec![None; 2 * ncopies];
    let mut dirichlet_exact = vec![false; 2 * ncopies];
    for (copy, &v) in topo.copy_node.iter().enumerate() {
        for c in 0..2 {
            dirichlet[2 * copy + c] = mech.dirichlet[2 * v as usize + c];
            dirichlet_exact[2 * copy + c] = mech.dirichlet_exact[2 * v as usize + c];
        }
    }
    mech.dirichlet = dirichlet;
    mech.dirichlet_exact = dirichlet_exact;
    for pl in plates.iter_mut() {
        pl.nodes = pl
            .nodes
            .iter()
            .flat_map(|&v| {
                let i = v as usize;
                topo.node_first_copy[i]..topo.node_first_copy[i + 1]
            })
            .collect();
    }

    let coupling = flow.and_then(|f| f.fractures.as_ref()).map(|fr| {
        let cubic: Vec<bool> = (0..nf)
            .map(|k| frac_of(k).permeability == FracturePermeability::CubicLaw)
            .collect();
        let permeability = (0..nf)
            .map(|k| {
                let f = frac_of(k);
                f.permeability.value(f.aperture)
            })
            .collect();
        let volume_change = (0..nf).map(|k| frac_of(k).volume_change).collect();
        let groups: std::collections::HashMap<u32, &Vec<u32>> = topo
            .node_fracture_cells
            .iter()
            .map(|(v, cells)| (*v, cells))
            .collect();
        let connections = fr
            .dfm
            .connections
            .iter()
            .map(|c| match c.kind {
                crate::physics::flow::dfm::ConnKind::MatrixFracture => {
                    cubic[c.b as usize].then(|| {
                        // alpha_f at w0 with the cubic law: 2 L (w0^2/12) / w0 = L w0 / 6.
                        let k = c.b as usize;
                        let alpha_f = topo.cells[k].length * law[k].aperture / 6.0;
                        ConnLaw::MatrixFracture {
                            inv_alpha_matrix: (1.0 / c.transmissibility - 1.0 / alpha_f).max(0.0),
                        }
                    })
                }
                crate::physics::flow::dfm::ConnKind::FractureFracture => {
                    let (na, nb) = (
                        topo.cells[c.a as usize].nodes,
                        topo.cells[c.b as usize].nodes,
                    );
                    let shared = na.iter().copied().find(|v| nb.contains(v));
                    let group = shared.and_then(|v| groups.get(&v)).map(|g| (*g).clone());
                    group
                        .filter(|g| g.iter().any(|&k| cubic[k as usize]))
                        .map(|group| ConnLaw::FractureFracture { group })
                }
            })
            .collect();
        ApertureCoupling {
            cubic,
            volume_change,
            permeability,
            connections,
        }
    });

    let split = split_mesh(mesh, &topo);
    let faces = FractureMechanics {
        faces: topo.face_copies.clone(),
        geometry,
        law,
        prescribed,
        owner: Vec::new(),
        coupling,
    };
    Ok(SplitScene {
        topo,
        mesh: split,
        faces,
    })
}
