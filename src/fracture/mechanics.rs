//! From a case with fractures and mechanics to the split-node scene: the topology, the split mesh,
//! the face data of [`crate::system::FractureMechanics`], the mechanics boundary data moved to node
//! copies (pieces cut loose are refused later, by [`crate::singular`]).

use super::{build_indexed, split_mesh, EdgeIndex, FractureTopology};
use crate::case::{Case, Fracture, FracturePermeability};
use crate::dof::PlateSpec;
use crate::mesh::Mesh;
use crate::physics::flow::dfm::{ConnKind, Dfm, DfmConnection};
use crate::physics::interface::{FaceGeometry, FaceLaw};
use crate::system::{ApertureCoupling, ConnLaw, FlowData, FractureMechanics, MechanicsData};
use std::collections::HashMap;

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
    let index = EdgeIndex::of(mesh);
    let topo =
        build_indexed(mesh, &index, &edges).map_err(|e| format!("{src}: [[fracture]]: {e}"))?;
    drop(index);
    let seg_frac = crate::scene::segment_fractures(case);
    // The case fracture of each fracture cell.
    let fracs: Vec<&Fracture> = (0..topo.cells.len())
        .map(|k| &case.fractures[seg_frac[edges[k].1 as usize]])
        .collect();

    let geometry: Vec<FaceGeometry> = topo
        .cells
        .iter()
        .map(|c| FaceGeometry {
            normal: c.normal,
            length: c.length,
        })
        .collect();
    let law = face_laws(&fracs);
    let prescribed = if flow.is_none() {
        let p0 = case.flow.initial_pressure;
        fracs
            .iter()
            .map(|f| f.pressure.map(|p| p - p0).unwrap_or(0.0))
            .collect()
    } else {
        Vec::new()
    };

    move_to_copies(&topo, mech, plates);

    let coupling = flow
        .and_then(|f| f.fractures.as_ref())
        .map(|fr| aperture_coupling(&topo, &law, &fracs, &fr.dfm));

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

/// The face law of each fracture cell, from its case fracture (`fracs[k]`).
fn face_laws(fracs: &[&Fracture]) -> Vec<FaceLaw> {
    fracs
        .iter()
        .map(|f| FaceLaw {
            kn: f.normal_stiffness,
            ks: f.shear_stiffness,
            biot: f.biot_coefficient,
            aperture: f.aperture,
            contact: f.contact_stiffness,
        })
        .collect()
}

/// Moves the node data to the copies: every copy of a node inherits its displacement conditions,
/// and a plate holds every copy of its nodes.
fn move_to_copies(topo: &FractureTopology, mech: &mut MechanicsData, plates: &mut [PlateSpec]) {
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
}

/// The dependence of the fracture flow on the opening: per fracture cell its law (cubic or fixed
/// permeability, volume change), and per connection of `dfm` its law when it involves a cubic-law
/// cell.
fn aperture_coupling(
    topo: &FractureTopology,
    law: &[FaceLaw],
    fracs: &[&Fracture],
    dfm: &Dfm,
) -> ApertureCoupling {
    let cubic: Vec<bool> = fracs
        .iter()
        .map(|f| f.permeability == FracturePermeability::CubicLaw)
        .collect();
    let permeability = fracs
        .iter()
        .map(|f| f.permeability.value(f.aperture))
        .collect();
    let volume_change = fracs.iter().map(|f| f.volume_change).collect();
    let groups: HashMap<u32, &Vec<u32>> = topo
        .node_fracture_cells
        .iter()
        .map(|(v, cells)| (*v, cells))
        .collect();
    let connections = dfm
        .connections
        .iter()
        .map(|c| connection_law(topo, law, &cubic, &groups, c))
        .collect();
    ApertureCoupling {
        cubic,
        volume_change,
        permeability,
        connections,
    }
}

/// The law of DFM connection `c` when it involves a cubic-law cell (`cubic`), else `None`: the
/// matrix half transmissibility of a matrix-fracture connection, the fracture cells at the shared
/// node (`groups`) of a fracture-fracture one.
fn connection_law(
    topo: &FractureTopology,
    law: &[FaceLaw],
    cubic: &[bool],
    groups: &HashMap<u32, &Vec<u32>>,
    c: &DfmConnection,
) -> Option<ConnLaw> {
    match c.kind {
        ConnKind::MatrixFracture => {
            cubic[c.b as usize].then(|| {
                // alpha_f at w0 with the cubic law: 2 L (w0^2/12) / w0 = L w0 / 6.
                let k = c.b as usize;
                let alpha_f = topo.cells[k].length * law[k].aperture / 6.0;
                ConnLaw::MatrixFracture {
                    inv_alpha_matrix: (1.0 / c.transmissibility - 1.0 / alpha_f).max(0.0),
                }
            })
        }
        ConnKind::FractureFracture => {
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dof::{DofMap, Fields};
    use crate::partition::Partition;
    use crate::system::{DenseSink, StepInfo, System};

    /// A coupled scene with an X junction, a T junction, a fracture ending on the boundary and one
    /// with an interior tip; cubic law, volume change, storage, springs, contact and gravity on.
    const CASE: &str = r#"
[physics]
mechanics = true
flow = true
[domain]
vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
[domain.parts]
bottom = [0]
right = [1]
top = [2]
left = [3]
[mesh]
size = 0.3
[material]
young_modulus = 1.0e9
poisson_ratio = 0.3
porosity = 0.2
permeability = 1.0e-13
biot_coefficient = 0.9
density = 2000.0
[fluid]
viscosity = 1.0e-3
compressibility = 1.0e-9
density = 1000.0
[flow]
gravity = true
initial_pressure = 1.0e5
[loads]
gravity = [0.0, -9.81]
[[fracture]]
name = "a"
points = [[0.1, 0.2], [0.9, 0.8]]
aperture = 1.0e-4
permeability = "cubic"
normal_stiffness = 2.0e10
shear_stiffness = 1.0e9
biot_coefficient = 0.8
contact_stiffness = 1.0e12
volume_change = true
storage = true
[[fracture]]
name = "b"
points = [[0.2, 0.7], [0.8, 0.3]]
aperture = 2.0e-4
permeability = "cubic"
normal_stiffness = 1.0e10
volume_change = true
[[fracture]]
name = "c"
points = [[0.7, 0.65], [0.7, 1.0]]
aperture = 1.0e-4
permeability = 1.0e-9
normal_stiffness = 1.0e10
[[boundary]]
part = "bottom"
ux = 0.0
uy = 0.0
[[boundary]]
part = "left"
ux = 0.0
[[boundary]]
part = "top"
traction = [0.0, -1.0e5]
pressure = 110190.0
[time]
end = 1.0
steps = 1
"#;

    /// With fractures the P1-P0 stabilization follows the matrix faces the DFM keeps (it was
    /// silently off before: the face list changed length).
    #[test]
    fn stabilization_stays_on_with_fractures() {
        let case = crate::case::from_str(CASE, "stab.toml", &[]).expect("case");
        let mesh = crate::mesh::build_mesh(&case).expect("mesh");
        let flow = crate::scene::build(&case, &mesh)
            .expect("scene")
            .flow
            .unwrap();
        assert!(flow.fractures.is_some());
        assert_eq!(flow.stabilization.len(), flow.tpfa.faces.len());
        let (lam, mu) = crate::physics::mechanics::lame(1.0e9, 0.3);
        for (s, f) in flow.stabilization.iter().zip(&flow.tpfa.faces) {
            let expect = f.length * f.length / (4.0 * (lam + 2.0 * mu));
            assert!((s - expect).abs() <= 1e-12 * expect, "{s} vs {expect}");
        }
    }

    /// A coupled fractured scene (case text `text`) on one rank: the split mesh, its DOFs, the
    /// numbers of cells and fracture cells, and the physics that [`System`] takes over.
    struct OneRank {
        mesh: Mesh,
        dofs: DofMap,
        cells: usize,
        faces: usize,
    }

    type Physics = (MechanicsData, FlowData, FractureMechanics);

    fn one_rank(text: &str) -> (OneRank, Physics) {
        let case = crate::case::from_str(text, "fd.toml", &[]).expect("case");
        let mesh = crate::mesh::build_mesh(&case).expect("mesh");
        let scene = crate::scene::build(&case, &mesh).expect("scene");
        let (mut mech, flow, mut plates) = (scene.mech.unwrap(), scene.flow, scene.plates);
        let mut split = build_split(&case, &mesh, &mut mech, &mut plates, flow.as_ref()).unwrap();
        assert!(split.topo.junctions.len() >= 2, "X and T junctions");
        let nc = mesh.num_cells();
        let part = Partition::from_cell_owner(&split.mesh, 1, vec![0; nc]);
        let mut flow = flow.unwrap();
        let nf = split.faces.faces.len();
        flow.fractures.as_mut().unwrap().owner = vec![0; nf];
        split.faces.owner = vec![0; nf];
        let dofs = DofMap::with_fractures(
            &part,
            Fields {
                displacement: true,
                pressure: true,
            },
            &[],
            &vec![0; nf],
        );
        let s = OneRank {
            mesh: split.mesh,
            dofs,
            cells: nc,
            faces: nf,
        };
        (s, (mech, flow, split.faces))
    }

    fn system(s: &OneRank, (mech, flow, faces): Physics) -> System<'_> {
        let part = Partition::from_cell_owner(&s.mesh, 1, vec![0; s.cells]);
        System::with_fracture_mechanics(
            &s.mesh,
            &s.dofs,
            &part,
            0,
            Some(mech),
            Some(flow),
            Some(faces),
        )
    }

    /// Without contact the u-u block of the Jacobian is the same in every state and at every step
    /// length (the cubic law and the face pressure enter the flow rows and the u-pf block only), so a
    /// coupled scene without contact keeps its "u" preconditioner for the run, Newton iterations
    /// included (`app::keep_u_preconditioner`). With contact it changes with the state.
    #[test]
    fn displacement_block_depends_on_the_state_only_through_contact() {
        let uu_block = |text: &str| {
            let (scene, physics) = one_rank(text);
            let sys = system(&scene, physics);
            let n = scene.dofs.global_size();
            let nu = scene.dofs.field_counts().0;
            let slots = sys.layout.global.clone();
            // Displacements of the size of the aperture (some faces in contact), then none.
            let state = |amp: f64| -> Vec<f64> {
                (0..slots.len())
                    .map(|i| {
                        let r = ((i as f64 * 12.9898).sin() * 43758.5453).fract();
                        if (slots[i] as usize) < nu {
                            amp * r
                        } else {
                            1.0e5 + 3e2 * r
                        }
                    })
                    .collect()
            };
            [(3e-4, 0.0), (0.0, 100.0)].map(|(amp, dt)| {
                let mut jac = DenseSink::new_matrix(n);
                sys.jacobian(&state(amp), StepInfo { dt, time: dt }, &mut jac);
                (0..nu)
                    .flat_map(|r| jac.data[r * n..r * n + nu].to_vec())
                    .collect::<Vec<f64>>()
            })
        };
        let without = CASE.replace("contact_stiffness = 1.0e12\n", "");
        assert_ne!(without, CASE);
        let [a, b] = uu_block(&without);
        assert!(a.iter().any(|&v| v != 0.0));
        assert_eq!(a, b, "u-u block without contact");
        let [a, b] = uu_block(CASE);
        assert_ne!(a, b, "with contact the u-u block follows the state");
    }

    /// The full coupled Jacobian (u, p, pf blocks) with the cubic law and contact against central
    /// finite differences of the residual, each entry relative to the largest entry of its row
    /// within its block.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn coupled_fracture_jacobian_matches_finite_differences() {
        let (scene, physics) = one_rank(CASE);
        let sys = system(&scene, physics);
        let (dofs, split_mesh, nc, nf) = (&scene.dofs, &scene.mesh, scene.cells, scene.faces);
        let n = dofs.global_size();
        let (nu, np) = dofs.field_counts();
        let field = |g: usize| {
            if g < nu {
                0
            } else if g < nu + np {
                1
            } else {
                2
            }
        };
        let slots = sys.layout.global.clone();
        // Hydrostatic base pressures (rho_f g y below 1.2e5 Pa at y = 0, as the top boundary value) so
        // that the gravity-corrected
        // differences, hence the fluxes and the residual, stay small: finite differences would
        // otherwise lose their digits to round-off in rows with large matrix-fracture fluxes.
        let mut base = std::collections::HashMap::new();
        {
            let f = sys.flow.as_ref().unwrap();
            for c in 0..nc as u32 {
                base.insert(dofs.p(c), f.tpfa.cell_centres[c as usize][1]);
            }
            let fr = f.fractures.as_ref().unwrap();
            for k in 0..nf as u32 {
                base.insert(dofs.pf(k), fr.dfm.fracture_centres[k as usize][1]);
            }
        }
        // Displacements of the size of the aperture, so that some faces are in contact and some
        // cubic-law apertures sit on their floor; pressures hydrostatic +- 300 Pa.
        let x0: Vec<f64> = slots
            .iter()
            .enumerate()
            .map(|(i, &g)| {
                let r = ((i as f64 * 12.9898).sin() * 43758.5453).fract();
                if field(g as usize) == 0 {
                    3e-4 * r
                } else {
                    1.2e5 - 1000.0 * 9.81 * base[&g] + 3e2 * r
                }
            })
            .collect();
        // The old state close to x0, so that the residual (hence the FD round-off) stays small.
        let xold: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(i, v)| v * (1.0 - 1e-6 * (i % 50) as f64))
            .collect();
        let dir = sys.mech.as_ref().unwrap().dirichlet.clone();
        let mut is_dir = vec![false; n];
        for v in 0..split_mesh.num_nodes() as u32 {
            for c in 0..2 {
                if dir[2 * v as usize + c].is_some() {
                    is_dir[dofs.u(v, c) as usize] = true;
                }
            }
        }
        let mut contact = 0;
        let fm = sys.fmech.as_ref().unwrap();
        for (k, f) in fm.faces.iter().enumerate() {
            for e in 0..2 {
                let slot =
                    |v: u32, c: usize| x0[slots.iter().position(|&g| g == dofs.u(v, c)).unwrap()];
                let nrm = fm.geometry[k].normal;
                let w = (0..2)
                    .map(|c| (slot(f[0][e], c) - slot(f[1][e], c)) * nrm[c])
                    .sum::<f64>();
                if fm.law[k].contact > 0.0 && w + fm.law[k].aperture < 0.0 {
                    contact += 1;
                }
            }
        }
        println!("{contact} face ends in contact");
        assert!(contact > 0, "the state exercises the contact penalty");
        let mut u_rows = Vec::new();
        for dt in [0.0, 100.0] {
            let step = StepInfo { dt, time: dt };
            let mut jac = DenseSink::new_matrix(n);
            sys.jacobian(&x0, step, &mut jac);
            u_rows.push(
                (0..n)
                    .filter(|&r| field(r) == 0)
                    .flat_map(|r| jac.data[r * n..(r + 1) * n].to_vec())
                    .collect::<Vec<f64>>(),
            );
            let res = |x: &[f64]| {
                let mut r = DenseSink::new_vector(n);
                sys.residual(x, &xold, step, &mut r).unwrap();
                r.data
            };
            // Central differences with Richardson extrapolation, (4 D(h) - D(2h)) / 3: truncation
            // O(h^4), so that h can be large enough to keep round-off small.
            let mut fdj = vec![vec![0.0; n]; n];
            for (s, &g) in slots.iter().enumerate() {
                let g = g as usize;
                let h = if field(g) == 0 { 1e-7 } else { 1.0 };
                let d = |h: f64| {
                    let mut xp = x0.clone();
                    let mut xm = x0.clone();
                    xp[s] += h;
                    xm[s] -= h;
                    let (rp, rm) = (res(&xp), res(&xm));
                    (0..n)
                        .map(|row| (rp[row] - rm[row]) / (2.0 * h))
                        .collect::<Vec<f64>>()
                };
                let (d1, d2) = (d(h), d(2.0 * h));
                for row in 0..n {
                    if !(is_dir[row] || is_dir[g]) {
                        fdj[row][g] = (4.0 * d1[row] - d2[row]) / 3.0;
                    }
                }
            }
            let mut worst = [[0.0f64; 3]; 3];
            for r in 0..n {
                for bc in 0..3 {
                    let scale = (0..n)
                        .filter(|&c| field(c) == bc)
                        .map(|c| fdj[r][c].abs().max(jac.at(r, c).abs()))
                        .fold(0.0, f64::max);
                    for c in (0..n).filter(|&c| field(c) == bc) {
                        let d = (jac.at(r, c) - fdj[r][c]).abs();
                        if scale > 0.0 {
                            let b = &mut worst[field(r)][bc];
                            *b = b.max(d / scale);
                        }
                    }
                }
            }
            println!(
                "dt = {dt}: worst relative FD difference per block [u,p,pf]x[u,p,pf] = {worst:?}"
            );
            for (i, row) in worst.iter().enumerate() {
                for (j, w) in row.iter().enumerate() {
                    assert!(
                        *w <= 1e-6,
                        "dt = {dt}: block ({i},{j}) differs from FD by {w:e}"
                    );
                }
            }
        }
        // The displacement rows do not depend on the step length (only flow rows do), contact and
        // fracture pressure on the faces included: what keeping the "u" preconditioner across
        // step lengths relies on (`app::keep_u_preconditioner`).
        assert_eq!(u_rows[0], u_rows[1], "u rows at dt = 0 and dt = 100");
    }
}
