//! The spine of a run, in order: case -> mesh -> partition -> DOFs -> system -> solve -> output.

use crate::case::{self, Case, Geometry};
use crate::dof::{DofMap, Fields};
use crate::mesh::{self, Mesh};
use crate::output::pvd::Pvd;
use crate::output::summary::{ErrorRecord, MeshInfo, Summary};
use crate::output::vtu::{write_pvtu, write_vtu, CellsRef, FieldData, VtuPiece};
use crate::partition::{self, Partition};
use crate::petsc::{
    self, compose_near_null_space, IndexSet, Mat, NullSpace, Options, Snes, Stage, Vector,
};
use crate::physics::mechanics;
use crate::physics::quadrature::{barycentric_to_point, triangle_rule};
use crate::scene::{self, Exact, Scene};
use crate::solver::{self, CallbackStats, Callbacks, Gather, StepState};
use crate::system::{preallocation, System};
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::borrow::Cow;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Instant;

/// Arguments of `fracporo run`.
#[derive(Clone, Debug, Default)]
pub struct RunArgs {
    pub case: PathBuf,
    pub out: Option<PathBuf>,
    pub sets: Vec<String>,
    /// The `-options_file` arguments of the command line, in order (PETSc reads them at
    /// initialization and keeps no record of them in its options database).
    pub options_files: Vec<String>,
}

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

/// Builds or reads the mesh of a case.
pub fn build_mesh(case: &Case) -> Result<Mesh, AppError> {
    let src = case.source.display();
    let mesh = match &case.geometry {
        Geometry::Polygon {
            vertices,
            edge_parts,
            part_names,
        } => {
            let spec = mesh::mesher::MeshSpec {
                vertices: vertices.clone(),
                edge_parts: edge_parts.clone(),
                part_names: part_names.clone(),
                size: case.mesh.size.unwrap_or(0.0),
                min_angle_deg: case.mesh.min_angle,
                refine: case
                    .mesh
                    .refine
                    .iter()
                    .map(|r| mesh::mesher::SizePoint {
                        point: r.point,
                        size: r.size,
                        radius: r.radius,
                    })
                    .collect(),
                extra_segments: scene::fracture_segments(case),
            };
            mesh::mesher::mesh_polygon(&spec)
                .map_err(|e| AppError::Input(format!("{src}: [domain]/[mesh]: {e}")))?
        }
        Geometry::MeshFile(path) => {
            let mut m = mesh::gmsh::read_msh(path)
                .map_err(|e| AppError::Input(format!("{src}: mesh.file: {e}")))?;
            let names: Vec<&str> = case.fractures.iter().map(|f| f.name.as_str()).collect();
            mesh::gmsh::fractures_from_curves(&mut m, &names).map_err(|e| {
                AppError::Input(format!("{src}: mesh.file `{}`: {e}", path.display()))
            })?;
            m
        }
    };
    case.check_parts(&mesh.part_names)
        .map_err(|e| AppError::Input(e.to_string()))?;
    Ok(mesh)
}

/// The fields of the whole mesh at one time, on every rank (the mesh is replicated).
struct Fieldset {
    /// Displacement per node (empty without mechanics).
    u: Vec<[f64; 2]>,
    /// Pressure per cell (empty without flow).
    p: Vec<f64>,
    /// Plate displacements.
    plates: Vec<f64>,
    /// Pressure per fracture cell (empty without fractures).
    pf: Vec<f64>,
}

/// Gathers the distributed solution into mesh-ordered arrays on every rank.
fn gather_fields(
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

/// Errors against the exact solution at time t, reduced over ranks (owned cells only).
#[allow(clippy::too_many_arguments)]
fn compute_errors(
    world: &SimpleCommunicator,
    mesh: &Mesh,
    cells: &[u32],
    exact: &Exact,
    fs: &Fieldset,
    d: Option<&nalgebra::Matrix3<f64>>,
    p0: f64,
    t: f64,
) -> BTreeMap<String, f64> {
    let mut acc = [0.0f64; 8];
    let ue = |c: u32| -> [f64; 6] {
        let tr = mesh.triangles[c as usize];
        let mut u = [0.0; 6];
        for a in 0..3 {
            u[2 * a] = fs.u[tr[a] as usize][0];
            u[2 * a + 1] = fs.u[tr[a] as usize][1];
        }
        u
    };
    for &c in cells {
        let x = mesh.cell_coords(c);
        if !fs.u.is_empty() && exact.has_displacement() {
            if let (Exact::Elastic(e), Some(d)) = (exact, d) {
                let r = mechanics::element_error_contributions(
                    &x,
                    &ue(c),
                    d,
                    |p| e.displacement(p),
                    |p| e.gradient(p),
                );
                acc[0] += r.l2_error_squared;
                acc[1] += r.l2_exact_squared;
                acc[2] += r.energy_error_squared;
                acc[3] += r.energy_exact_squared;
            } else {
                let u = ue(c);
                let (area, _) = crate::geometry::p1_gradients(&x);
                for &(l, w) in triangle_rule(5) {
                    let p = barycentric_to_point(&x, l);
                    let uh = [
                        l[0] * u[0] + l[1] * u[2] + l[2] * u[4],
                        l[0] * u[1] + l[1] * u[3] + l[2] * u[5],
                    ];
                    let ex = exact.displacement(p, t);
                    acc[0] += area * w * ((uh[0] - ex[0]).powi(2) + (uh[1] - ex[1]).powi(2));
                    acc[1] += area * w * (ex[0] * ex[0] + ex[1] * ex[1]);
                }
            }
        }
        if !fs.p.is_empty() && exact.pressure(x[0], t).is_some() {
            let (area, _) = crate::geometry::p1_gradients(&x);
            let ph = fs.p[c as usize] - p0;
            for &(l, w) in triangle_rule(5) {
                let p = barycentric_to_point(&x, l);
                let ex = exact.pressure(p, t).unwrap_or(0.0);
                acc[4] += area * w * (ph - ex).powi(2);
                acc[5] += area * w * ex * ex;
            }
        }
    }
    let mut g = [0.0f64; 8];
    world.all_reduce_into(&acc[..], &mut g[..], SystemOperation::sum());
    let mut out = BTreeMap::new();
    let rel = |a: f64, b: f64| if b > 0.0 { (a / b).sqrt() } else { a.sqrt() };
    if !fs.u.is_empty() && g[1] > 0.0 {
        out.insert("displacement_l2_rel".to_string(), rel(g[0], g[1]));
        if exact.is_elastic() {
            out.insert("displacement_energy_rel".to_string(), rel(g[2], g[3]));
        }
    }
    if g[5] > 0.0 {
        out.insert("pressure_l2_rel".to_string(), rel(g[4], g[5]));
    }
    out
}

/// Openings and slips at the two ends of every fracture cell, from the gathered displacement (on
/// the split mesh).
fn face_jumps(fm: &crate::system::FractureMechanics, fs: &Fieldset) -> Vec<([f64; 2], [f64; 2])> {
    fm.faces
        .iter()
        .zip(&fm.geometry)
        .map(|(f, g)| {
            let mut u = [0.0; 8];
            for side in 0..2 {
                for e in 0..2 {
                    let v = fs.u[f[side][e] as usize];
                    u[4 * side + 2 * e] = v[0];
                    u[4 * side + 2 * e + 1] = v[1];
                }
            }
            crate::physics::interface::end_jumps(&u, g)
        })
        .collect()
}

/// Sneddon's crack: relative L2 error of the opening over the crack without the 10% of its length
/// nearest each tip (|s| <= 0.8 a), with the opening linear on each fracture cell (5-point Gauss on
/// the clipped piece). Computed from the gathered fields, so the same on every rank.
fn opening_error(mesh: &Mesh, system: &System, fs: &Fieldset, exact: &Exact) -> Option<f64> {
    let Exact::Sneddon {
        centre,
        tangent,
        half_length,
        ..
    } = exact
    else {
        return None;
    };
    let fm = system.fmech.as_ref()?;
    let smax = 0.8 * half_length;
    let (mut num, mut den) = (0.0, 0.0);
    for (f, (w, _)) in fm.faces.iter().zip(face_jumps(fm, fs)) {
        let x = [mesh.points[f[0][0] as usize], mesh.points[f[0][1] as usize]];
        let s = x.map(|p| (p[0] - centre[0]) * tangent[0] + (p[1] - centre[1]) * tangent[1]);
        let (lo, hi) = (s[0].min(s[1]).max(-smax), s[0].max(s[1]).min(smax));
        if hi <= lo || (s[1] - s[0]).abs() == 0.0 {
            continue;
        }
        for &(xi, wt) in crate::physics::quadrature::line_rule(9) {
            let sq = lo + (hi - lo) * xi;
            let t = (sq - s[0]) / (s[1] - s[0]);
            let wh = (1.0 - t) * w[0] + t * w[1];
            let p = [centre[0] + sq * tangent[0], centre[1] + sq * tangent[1]];
            let we = exact.opening(p).unwrap_or(0.0);
            let jw = (hi - lo) * wt;
            num += jw * (wh - we).powi(2);
            den += jw * we * we;
        }
    }
    (den > 0.0).then(|| (num / den).sqrt())
}

/// Quantities of interest at time t (same on every rank): top settlement, centre pressure, plate
/// displacement, with their exact values when known.
fn quantities(
    mesh: &Mesh,
    fs: &Fieldset,
    d: Option<&nalgebra::Matrix3<f64>>,
    exact: Option<&Exact>,
    centres: Option<&[[f64; 2]]>,
    p0: f64,
    t: f64,
) -> BTreeMap<String, f64> {
    let mut q = BTreeMap::new();
    if let (Some(d), false) = (d, fs.u.is_empty()) {
        // Elastic strain energy 1/2 u^T K u (J per m).
        let mut e = 0.0;
        for c in 0..mesh.num_cells() as u32 {
            let tr = mesh.triangles[c as usize];
            let mut u = [0.0; 6];
            for a in 0..3 {
                u[2 * a] = fs.u[tr[a] as usize][0];
                u[2 * a + 1] = fs.u[tr[a] as usize][1];
            }
            let k = mechanics::element_stiffness(&mesh.cell_coords(c), d);
            for i in 0..6 {
                for j in 0..6 {
                    e += 0.5 * u[i] * k[(i, j)] * u[j];
                }
            }
        }
        q.insert("strain_energy".to_string(), e);
    }
    if !fs.u.is_empty() {
        let max = fs.u.iter().map(|u| u[0].hypot(u[1])).fold(0.0, f64::max);
        q.insert("max_displacement".to_string(), max);
        if let Some(top) = mesh.part_id("top") {
            let mut nodes: Vec<u32> = mesh
                .boundary_edges
                .iter()
                .filter(|e| e.part == top)
                .flat_map(|e| e.nodes)
                .collect();
            nodes.sort_unstable();
            nodes.dedup();
            if !nodes.is_empty() {
                let mean =
                    nodes.iter().map(|&n| fs.u[n as usize][1]).sum::<f64>() / nodes.len() as f64;
                q.insert("top_uy".to_string(), mean);
                if let Some(e) = exact {
                    if !e.is_elastic() {
                        let ex = nodes
                            .iter()
                            .map(|&n| e.displacement(mesh.points[n as usize], t)[1])
                            .sum::<f64>()
                            / nodes.len() as f64;
                        q.insert("top_uy_exact".to_string(), ex);
                    }
                }
            }
        }
        for (k, v) in fs.plates.iter().enumerate() {
            q.insert(format!("plate_{k}_displacement"), *v);
        }
    }
    if !fs.p.is_empty() {
        let (pmin, pmax) =
            fs.p.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &p| {
                    (a.0.min(p), a.1.max(p))
                });
        q.insert("pressure_min".to_string(), pmin);
        q.insert("pressure_max".to_string(), pmax);
        if let Some(cc) = centres {
            // The cell nearest the lowest-left corner: the centre of Mandel's slab, the base of Terzaghi's column.
            let origin = mesh
                .points
                .iter()
                .fold([f64::INFINITY; 2], |a, p| [a[0].min(p[0]), a[1].min(p[1])]);
            let c0 = (0..mesh.num_cells())
                .min_by(|&a, &b| {
                    let da = (cc[a][0] - origin[0]).hypot(cc[a][1] - origin[1]);
                    let db = (cc[b][0] - origin[0]).hypot(cc[b][1] - origin[1]);
                    da.total_cmp(&db)
                })
                .unwrap_or(0);
            q.insert("corner_pressure".to_string(), fs.p[c0] - p0);
            if let Some(e) = exact.and_then(|e| e.pressure(cc[c0], t)) {
                q.insert("corner_pressure_exact".to_string(), e);
            }
        }
    }
    q
}

/// The points used by `cells` (ascending mesh numbers) and the cells renumbered into them.
fn compact_points<const K: usize>(
    num_points: usize,
    cells: impl Iterator<Item = [u32; K]> + Clone,
) -> (Vec<u32>, Vec<[u32; K]>) {
    let mut local = vec![u32::MAX; num_points];
    for c in cells.clone() {
        for v in c {
            local[v as usize] = 0;
        }
    }
    let mut used = Vec::new();
    for (v, l) in local.iter_mut().enumerate() {
        if *l == 0 {
            *l = used.len() as u32;
            used.push(v as u32);
        }
    }
    let renumbered = cells.map(|c| c.map(|v| local[v as usize])).collect();
    (used, renumbered)
}

/// `values` at `ids`, or all of `values` (borrowed, no copy) without ids.
fn subset<'a, T: Copy>(values: &'a [T], ids: Option<&[u32]>) -> Cow<'a, [T]> {
    match ids {
        Some(ids) => Cow::Owned(ids.iter().map(|&i| values[i as usize]).collect()),
        None => Cow::Borrowed(values),
    }
}

/// Every rank learns whether a write succeeded on every rank: its own error, or that of the lowest
/// failing rank (sent to every rank, so that rank 0, which reports the run's error, can name it).
fn agree(
    world: &SimpleCommunicator,
    what: &str,
    res: Result<(), AppError>,
) -> Result<(), AppError> {
    let rank = world.rank();
    let mine = if res.is_err() { rank } else { i32::MAX };
    let mut first = i32::MAX;
    world.all_reduce_into(&mine, &mut first, SystemOperation::min());
    if first == i32::MAX {
        return res;
    }
    let mut why = match &res {
        Err(e) if rank == first => e.to_string().into_bytes(),
        _ => Vec::new(),
    };
    let mut len = why.len() as u64;
    let root = world.process_at_rank(first);
    root.broadcast_into(&mut len);
    why.resize(len as usize, 0);
    root.broadcast_into(&mut why[..]);
    res.and(Err(AppError::Run(format!(
        "rank {first} could not write its part of {what}: {}",
        String::from_utf8_lossy(&why)
    ))))
}

/// Writes one output time, every file atomically. On one rank the matrix goes into one VTU; on
/// several, every rank writes the VTU of its own cells (`NAME_TTTT/NAME_TTTT_RANK.vtu`, with the
/// mesh numbers of its points and cells as `node_id` and `cell_id`) and rank 0 the `.pvtu` that
/// joins them. Rank 0 also writes the line samples, the fracture VTU and the updated PVD index.
/// Collective: every rank returns the same success or failure.
#[allow(clippy::too_many_arguments)]
fn write_output(
    world: &SimpleCommunicator,
    dir: &Path,
    case_name: &str,
    index: usize,
    t: f64,
    mesh: &Mesh,
    part: &Partition,
    fs: &Fieldset,
    d: Option<&nalgebra::Matrix3<f64>>,
    biot: f64,
    p0: f64,
    exact: Option<&Exact>,
    fractures: (&[[u32; 2]], &dyn Fn() -> Vec<CellArray>),
    lines: Option<(&[case::SampleLine], &crate::mesh::CellLocator)>,
    pvd: &mut Pvd,
) -> Result<(), AppError> {
    let (rank, nranks) = (world.rank() as usize, world.size() as usize);
    let pieces = nranks > 1;
    // The cells and points of this rank's file: the whole mesh on one rank, its own cells (and the
    // points they use) on several.
    let cells: Vec<u32> = if pieces {
        part.owned_cells(rank)
    } else {
        (0..mesh.num_cells() as u32).collect()
    };
    // On one rank the mesh's own points, triangles and fields are written as they are.
    let compact = pieces.then(|| {
        compact_points(
            mesh.num_nodes(),
            cells.iter().map(|&c| mesh.triangles[c as usize]),
        )
    });
    let (nodes, triangles) = match &compact {
        Some((nodes, triangles)) => (Some(&nodes[..]), &triangles[..]),
        None => (None, &mesh.triangles[..]),
    };
    let own_cells = pieces.then_some(&cells[..]);
    let points = subset(&mesh.points, nodes);
    let rank_of: Vec<f64> = cells
        .iter()
        .map(|&c| part.cell_owner[c as usize] as f64)
        .collect();
    let mut u = Cow::Borrowed(&[][..]);
    let mut p = Cow::Borrowed(&[][..]);
    let mut strain = Vec::new();
    let mut stress = Vec::new();
    let mut total = Vec::new();
    let mut exact_u = Vec::new();
    let mut err_u = Vec::new();
    let mut exact_p = Vec::new();
    if !fs.p.is_empty() {
        p = subset(&fs.p, own_cells);
    }
    if let Some(d) = d {
        u = subset(&fs.u, nodes);
        for &c in &cells {
            let tr = mesh.triangles[c as usize];
            let mut ue = [0.0; 6];
            for a in 0..3 {
                ue[2 * a] = fs.u[tr[a] as usize][0];
                ue[2 * a + 1] = fs.u[tr[a] as usize][1];
            }
            // Tensors as [xx, yy, zz, xy]: the strain with its tensor shear (half the engineering
            // shear) and ε_zz = 0, the stresses with σ_zz of plane strain.
            let e = mechanics::element_strain(&mesh.cell_coords(c), &ue);
            let s = mechanics::element_stress(d, e);
            let szz = mechanics::out_of_plane_stress(d, e);
            let dp = if fs.p.is_empty() {
                0.0
            } else {
                biot * (fs.p[c as usize] - p0)
            };
            strain.push([e[0], e[1], 0.0, 0.5 * e[2]]);
            stress.push([s[0], s[1], szz, s[2]]);
            total.push([s[0] - dp, s[1] - dp, szz - dp, s[2]]);
        }
        if let Some(ex) = exact {
            exact_u = points.iter().map(|&x| ex.displacement(x, t)).collect();
            err_u = u
                .iter()
                .zip(&exact_u)
                .map(|(a, b)| [a[0] - b[0], a[1] - b[1]])
                .collect();
        }
    }
    if let Some(ex) = exact {
        if !fs.p.is_empty() {
            exact_p = cells
                .iter()
                .map(|&c| ex.pressure(mesh.centroid(c), t).unwrap_or(0.0) + p0)
                .collect();
        }
    }
    let mut point_data = Vec::new();
    if !u.is_empty() {
        point_data.push(("displacement", FieldData::Vector2(&u)));
        if !exact_u.is_empty() {
            point_data.push(("displacement_exact", FieldData::Vector2(&exact_u)));
            point_data.push(("displacement_error", FieldData::Vector2(&err_u)));
        }
    }
    let mut cell_data = Vec::new();
    if !p.is_empty() {
        cell_data.push(("pressure", FieldData::Scalar(&p)));
        if !exact_p.is_empty() {
            cell_data.push(("pressure_exact", FieldData::Scalar(&exact_p)));
        }
    }
    if !strain.is_empty() {
        cell_data.push(("strain", FieldData::PlaneTensor(&strain)));
        cell_data.push(("effective_stress", FieldData::PlaneTensor(&stress)));
        if !p.is_empty() {
            cell_data.push(("total_stress", FieldData::PlaneTensor(&total)));
        }
    }
    cell_data.push(("rank", FieldData::Scalar(&rank_of)));
    if let Some(nodes) = nodes {
        point_data.push(("node_id", FieldData::Ids(nodes)));
        cell_data.push(("cell_id", FieldData::Ids(&cells)));
    }
    let piece = VtuPiece {
        points: &points,
        cells: CellsRef::Triangles(triangles),
        point_data,
        cell_data,
    };
    let stem = format!("{case_name}_{index:04}");
    let cannot = |path: &Path, e: std::io::Error| {
        AppError::Run(format!("cannot write {}: {e}", path.display()))
    };
    let file = if pieces {
        let sub = dir.join(&stem);
        let path = sub.join(piece_file(&stem, rank));
        let res = std::fs::create_dir_all(&sub)
            .and_then(|_| write_vtu(&path, &piece))
            .map_err(|e| cannot(&path, e));
        agree(world, &format!("{stem}.pvtu"), res)?;
        format!("{stem}.pvtu")
    } else {
        format!("{stem}.vtu")
    };
    // Rank 0: the matrix file (or the .pvtu of the pieces), the line samples, the fractures, the PVD.
    let res = (|| {
        if rank != 0 {
            return Ok(());
        }
        let path = dir.join(&file);
        if pieces {
            let sources: Vec<String> = (0..nranks)
                .map(|r| format!("{stem}/{}", piece_file(&stem, r)))
                .collect();
            write_pvtu(&path, &piece, &sources).map_err(|e| cannot(&path, e))?;
        } else {
            write_vtu(&path, &piece).map_err(|e| cannot(&path, e))?;
        }
        remove_stale_matrix_files(dir, &stem, pieces.then_some(nranks));
        pvd.add(t, &file, 0);
        if let Some((lines, locator)) = lines {
            for l in lines {
                write_line_sample(dir, case_name, index, t, mesh, locator, fs, l)?;
            }
        }
        if !fractures.0.is_empty() {
            // Fracture cells as their own line mesh (only the points they use), in the same time
            // series (part 1).
            let data = fractures.1();
            if !data.is_empty() {
                let (used, segments) =
                    compact_points(mesh.num_nodes(), fractures.0.iter().copied());
                let pts = subset(&mesh.points, Some(&used));
                let piece = VtuPiece {
                    points: &pts,
                    cells: CellsRef::Lines(&segments),
                    point_data: vec![],
                    cell_data: data
                        .iter()
                        .map(|(name, v)| (*name, FieldData::Scalar(v)))
                        .collect(),
                };
                let ffile = format!("{stem}_fractures.vtu");
                let path = dir.join(&ffile);
                write_vtu(&path, &piece).map_err(|e| cannot(&path, e))?;
                pvd.add(t, &ffile, 1);
            }
        }
        pvd.write().map_err(|e| cannot(pvd.path(), e))
    })();
    agree(world, &format!("the output at t = {t:e} s"), res)
}

/// The file name of rank `r`'s piece of output `stem` (in the directory `stem`).
fn piece_file(stem: &str, r: usize) -> String {
    format!("{stem}_{r}.vtu")
}

/// Removes what an earlier run into the same directory left of output `stem` in the other layout
/// (best effort: a file that cannot be removed is left): after pieces of `Some(n)` ranks, a
/// single `stem.vtu` and the pieces of ranks n and above; after a single file (`None`), the
/// `.pvtu`, every piece and their directory. So no file named like this output shows an older
/// result.
fn remove_stale_matrix_files(dir: &Path, stem: &str, pieces: Option<usize>) {
    // The other layout's index file, and the first piece this output does not write.
    let (other, first_stale) = match pieces {
        Some(n) => ("vtu", n),
        None => ("pvtu", 0),
    };
    let _ = std::fs::remove_file(dir.join(format!("{stem}.{other}")));
    let sub = dir.join(stem);
    for r in first_stale.. {
        let piece = sub.join(piece_file(stem, r));
        if !piece.exists() {
            break;
        }
        let _ = std::fs::remove_file(&piece);
    }
    if pieces.is_none() {
        let _ = std::fs::remove_dir(&sub);
    }
}

/// A named cell array of the fracture VTU.
type CellArray = (&'static str, Vec<f64>);

/// The cell arrays of the fracture VTU: pressure, apertures, fluxes (with flow); opening, slip and
/// the mechanical aperture `w0 + opening` (with mechanics).
fn fracture_cell_data(system: &System, fs: &Fieldset, flow_apertures: &[f64]) -> Vec<CellArray> {
    use crate::physics::interface;
    let mut out = Vec::new();
    // Opening and slip per fracture cell from the gathered displacement (split mesh).
    let mut hydraulic: Option<Vec<(f64, f64)>> = None;
    if let Some(fm) = &system.fmech {
        let mut opening = Vec::with_capacity(fm.faces.len());
        let mut slip = Vec::with_capacity(fm.faces.len());
        let mut aperture = Vec::with_capacity(fm.faces.len());
        let mut hyd = Vec::with_capacity(fm.faces.len());
        for (k, (w, sl)) in face_jumps(fm, fs).into_iter().enumerate() {
            let wn = 0.5 * (w[0] + w[1]);
            opening.push(wn);
            slip.push(0.5 * (sl[0] + sl[1]));
            let w0 = fm.law[k].aperture;
            aperture.push(w0 + wn);
            hyd.push(match &fm.coupling {
                Some(c) if c.cubic[k] => interface::hydraulic_aperture(w0, wn),
                _ => (w0, 0.0),
            });
        }
        if !fs.pf.is_empty() {
            out.push(("fracture_pressure", fs.pf.clone()));
        }
        out.push(("opening", opening));
        out.push(("slip", slip));
        out.push(("aperture", aperture));
        if fm.coupling.is_some() {
            out.push(("hydraulic_aperture", hyd.iter().map(|h| h.0).collect()));
        }
        hydraulic = Some(hyd);
    } else if !fs.pf.is_empty() {
        out.push(("fracture_pressure", fs.pf.clone()));
        out.push(("aperture", flow_apertures.to_vec()));
    }
    if !fs.pf.is_empty() {
        let t = |k: usize| match &hydraulic {
            Some(h) => {
                system
                    .connection_transmissibility(k as u32, &|c| h[c as usize])
                    .0
            }
            None => system
                .flow
                .as_ref()
                .and_then(|f| f.fractures.as_ref())
                .map_or(0.0, |fr| fr.dfm.connections[k].transmissibility),
        };
        let ff = fracture_fluxes(system.flow.as_ref(), fs, &t);
        out.push(("fracture_flux", ff.along));
        out.push(("matrix_exchange", ff.exchange));
    }
    out
}

/// Fluxes of the fracture cells (m^2/s per m of thickness): the mean magnitude of the along-fracture
/// fluxes through the cell's ends, and the net flow from the matrix into the cell.
#[derive(Default)]
struct FlowFields {
    along: Vec<f64>,
    exchange: Vec<f64>,
}

fn fracture_fluxes(
    flow: Option<&crate::system::FlowData>,
    fs: &Fieldset,
    transmissibility: &dyn Fn(usize) -> f64,
) -> FlowFields {
    use crate::physics::flow::dfm::ConnKind;
    let Some((f, fr)) = flow.and_then(|f| f.fractures.as_ref().map(|fr| (f, fr))) else {
        return FlowFields::default();
    };
    let n = fr.dfm.num_fracture_cells();
    let mut along = vec![0.0; n];
    let mut ends = vec![0usize; n];
    let mut exchange = vec![0.0; n];
    for (k, c) in fr.dfm.connections.iter().enumerate() {
        let t = transmissibility(k);
        match c.kind {
            ConnKind::MatrixFracture => {
                let q = f.mobility * t * (fs.p[c.a as usize] - fs.pf[c.b as usize]);
                exchange[c.b as usize] += q;
            }
            ConnKind::FractureFracture => {
                let q = (f.mobility * t * (fs.pf[c.a as usize] - fs.pf[c.b as usize])).abs();
                for k in [c.a, c.b] {
                    along[k as usize] += q;
                    ends[k as usize] += 1;
                }
            }
        }
    }
    for (a, e) in along.iter_mut().zip(&ends) {
        if *e > 0 {
            *a /= *e as f64;
        }
    }
    FlowFields { along, exchange }
}

/// Samples the matrix pressure along a line (the cell containing each point) and writes
/// `<case>_line_<name>_<index>.csv` (s, x, y, p) and a PNG plot of p against s.
#[allow(clippy::too_many_arguments)]
fn write_line_sample(
    dir: &Path,
    case_name: &str,
    index: usize,
    t: f64,
    mesh: &Mesh,
    locator: &crate::mesh::CellLocator,
    fs: &Fieldset,
    line: &case::SampleLine,
) -> Result<(), AppError> {
    use crate::output::plot::{line_plot, Series, Style};
    let n = line.points;
    let len = crate::geometry::length(line.from, line.to);
    let (has_p, has_u) = (!fs.p.is_empty(), !fs.u.is_empty());
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let a = k as f64 / (n - 1) as f64;
        let x = [
            line.from[0] + a * (line.to[0] - line.from[0]),
            line.from[1] + a * (line.to[1] - line.from[1]),
        ];
        if let Some(c) = locator.locate(mesh, x) {
            let mut row = vec![a * len, x[0], x[1]];
            if has_p {
                row.push(fs.p[c as usize]);
            }
            if has_u {
                // P1 interpolation in the cell (on the split mesh: the copies of that side).
                let xc = mesh.cell_coords(c);
                let l = crate::geometry::barycentric(&xc, x).unwrap_or([1.0 / 3.0; 3]);
                let t = mesh.triangles[c as usize];
                for comp in 0..2 {
                    row.push((0..3).map(|i| l[i] * fs.u[t[i] as usize][comp]).sum());
                }
            }
            rows.push(row);
        }
    }
    let stem = format!("{case_name}_line_{}_{index:04}", line.name);
    let io = |e: std::io::Error| {
        AppError::Run(format!("cannot write {}: {e}", dir.join(&stem).display()))
    };
    let mut header = vec!["s", "x", "y"];
    if has_p {
        header.push("pressure");
    }
    if has_u {
        header.extend(["ux", "uy"]);
    }
    crate::output::csv::write_csv(&dir.join(format!("{stem}.csv")), &header, &rows).map_err(io)?;
    let column = |j: usize| -> Vec<(f64, f64)> { rows.iter().map(|r| (r[0], r[j])).collect() };
    if has_p {
        line_plot(
            &dir.join(format!("{stem}.png")),
            &format!("pressure along {} at t = {t:.4e} s", line.name),
            "distance along the line (m)",
            "pressure (Pa)",
            &[Series::new("pressure", column(3), Style::Line)],
            false,
            false,
        )
        .map_err(io)?;
    }
    if has_u {
        let j = if has_p { 4 } else { 3 };
        line_plot(
            &dir.join(format!("{stem}_displacement.png")),
            &format!("displacement along {} at t = {t:.4e} s", line.name),
            "distance along the line (m)",
            "displacement (m)",
            &[
                Series::new("ux", column(j), Style::Line),
                Series::new("uy", column(j + 1), Style::Line),
            ],
            false,
            false,
        )
        .map_err(io)?;
    }
    Ok(())
}

/// Volumetric inflow (m^2/s per m of thickness, + = into the domain) through each boundary part with a
/// prescribed pressure, matrix faces and fracture ends together: `inflow_<part>`.
fn boundary_inflows(
    mesh: &Mesh,
    f: &crate::system::FlowData,
    fs: &Fieldset,
) -> BTreeMap<String, f64> {
    let mut q = BTreeMap::new();
    if fs.p.is_empty() {
        return q;
    }
    for (k, bf) in f.tpfa.boundary_faces.iter().enumerate() {
        if let Some(pb) = f.bc_pressure[k] {
            let c = bf.cell as usize;
            let dz = crate::geometry::dot(
                f.gravity,
                crate::geometry::sub(f.tpfa.cell_centres[c], bf.midpoint),
            );
            let out = f.mobility * bf.half_transmissibility * (fs.p[c] - pb - f.fluid_density * dz);
            *q.entry(format!("inflow_{}", mesh.part_names[bf.part as usize]))
                .or_insert(0.0) -= out;
        }
    }
    if let Some(fr) = &f.fractures {
        for &(fc, alpha, pb, xe) in &fr.boundary {
            let xf = fr.dfm.fracture_centres[fc as usize];
            let dz = crate::geometry::dot(f.gravity, crate::geometry::sub(xf, xe));
            let out = f.mobility * alpha * (fs.pf[fc as usize] - pb - f.fluid_density * dz);
            // The part of the end node: the first boundary edge touching it.
            let node = fr.dfm.fracture_cells[fc as usize]
                .0
                .into_iter()
                .find(|n| mesh.points[*n as usize] == xe);
            if let Some(e) = mesh
                .boundary_edges
                .iter()
                .find(|e| node.is_some_and(|n| e.nodes.contains(&n)))
            {
                *q.entry(format!("inflow_{}", mesh.part_names[e.part as usize]))
                    .or_insert(0.0) -= out;
            }
        }
    }
    q
}

/// Injection rate (m^2/s per m of thickness, + = injection) of each well in a fracture cell:
/// `well_rate_<name>`.
fn fracture_well_rates(f: &crate::system::FlowData, fs: &Fieldset) -> BTreeMap<String, f64> {
    let mut q = BTreeMap::new();
    let Some(fr) = f.fractures.as_ref().filter(|_| !fs.pf.is_empty()) else {
        return q;
    };
    for (&(fc, kind), name) in fr.wells.iter().zip(&fr.well_names) {
        let Ok(out) = kind.outflow(f.mobility, fs.pf[fc as usize]) else {
            continue;
        };
        let rate = -out;
        q.insert(format!("well_rate_{name}"), rate);
    }
    q
}

/// Default of `-fp_mass_balance_tol`: the global mass balance `max_i |R_i| / max_i S_i` of the
/// flow rows that a converged step of a linear scene is refined to. Above the round-off level of
/// the default cases (1e-10 to 5e-9), so that they never pay for it, and far below what a solve
/// that ignores the flow rows leaves (1.5e-2 on Terzaghi with a 1e8 s step).
pub const DEFAULT_BALANCE_TOL: f64 = 1e-8;

/// Mass-balance refinement of the run: steps refined, extra solves, worst balance after it.
#[derive(Default, Debug, Clone, Copy)]
struct Correction {
    steps: u64,
    solves: u64,
    /// Steps above the tolerance left alone because they were at the round-off of the unknowns.
    skipped: u64,
    worst: f64,
}

/// One SNES solve from `x` in the Solve stage: its report and the true residual norm at the result
/// (into `r`; NaN when the solve failed). Adds its wall time to `t_solve`.
fn timed_solve(
    snes: &mut Snes,
    x: &mut Vector,
    r: &mut Vector,
    stage: Stage,
    t_solve: &mut f64,
) -> Result<(petsc::Result<petsc::SolveReport>, f64), AppError> {
    stage.push()?;
    let t0 = Instant::now();
    let report = snes.solve(x);
    let res = match &report {
        Ok(_) => snes.residual_norm(x, r).unwrap_or(f64::NAN),
        Err(_) => f64::NAN,
    };
    *t_solve += t0.elapsed().as_secs_f64();
    Stage::pop()?;
    Ok((report, res))
}

/// This rank's local mass balance at `x` (`r` is the residual at `x`); with the round-off floor
/// `with_floor` (a Jacobian evaluation).
fn balance_at(
    system: &System,
    gather: &mut Gather,
    x: &Vector,
    r: &Vector,
    st: &solver::StepState,
    with_floor: bool,
) -> Result<solver::MassBalance, AppError> {
    let xl = gather.values(x)?;
    let mut scratch = r.duplicate()?;
    Ok(solver::local_mass_balance(
        system,
        &xl,
        st,
        r,
        &mut scratch,
        with_floor,
    )?)
}

/// `max_i |R_i| / max_i S_i` over the flow rows of every rank, and `max_i S_i`, from each rank's
/// [`balance_at`].
fn global_balance(world: &SimpleCommunicator, mb: &solver::MassBalance) -> (f64, f64) {
    let mut g = [0.0; 2];
    world.all_reduce_into(
        &[mb.max_residual, mb.max_scale][..],
        &mut g[..],
        SystemOperation::max(),
    );
    (if g[1] > 0.0 { g[0] / g[1] } else { 0.0 }, g[1])
}

/// The global balance that rounding the unknowns alone can cause, estimated with one residual
/// evaluation: every entry of `x` moved by one unit in the last place (sign from a hash of its
/// global index, so the same on any number of ranks), `max_i |R_i(x~) - R_i(x)|` over the flow rows,
/// over `max_s`. A correction cannot gain below it, so the refinement does not try.
fn rounding_floor(
    system: &System,
    world: &SimpleCommunicator,
    snes: &mut Snes,
    x: &Vector,
    r: &Vector,
    max_s: f64,
) -> Result<f64, AppError> {
    let mut xt = x.duplicate()?;
    xt.copy_from(x)?;
    let (lo, _) = xt.ownership_range()?;
    {
        let mut v = xt.view_mut()?;
        for (k, e) in v.iter_mut().enumerate() {
            if e.is_finite() && *e != 0.0 {
                let h = ((lo + k) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 63;
                let b = e.to_bits();
                *e = f64::from_bits(if h == 1 { b + 1 } else { b - 1 });
            }
        }
    }
    let mut rt = r.duplicate()?;
    snes.residual_norm(&xt, &mut rt)?;
    let (p0, np) = system.dofs.p_range_of(system.range);
    let (f0, nf) = system.dofs.pf_range_of(system.range);
    let (rv, tv) = (r.view()?, rt.view()?);
    let q = (p0..p0 + np)
        .chain(f0..f0 + nf)
        .map(|i| (tv[i - lo] - rv[i - lo]).abs())
        .fold(0.0, f64::max);
    let mut qg = 0.0;
    world.all_reduce_into(&q, &mut qg, SystemOperation::max());
    Ok(if max_s > 0.0 { qg / max_s } else { 0.0 })
}

/// [`solver::option_f64`], a bad value being an input error.
fn option_f64(key: &str, default: f64) -> Result<f64, AppError> {
    solver::option_f64(key, default).map_err(AppError::Input)
}

/// Multiplier of the fixed-stress term b^2 / K_dr (PETSc option `-fp_fixed_stress_scale`, default 1).
fn fixed_stress_scale() -> Result<f64, AppError> {
    option_f64("-fp_fixed_stress_scale", 1.0)
}

/// Exact preallocation of the pressure-pressure block in the numbering of the "p" split (matrix
/// and fracture pressures): TPFA faces and the DFM pairs `fracture_pairs` (global DOFs).
fn pressure_preallocation(
    tpfa: &crate::physics::flow::Tpfa,
    dofs: &DofMap,
    rank: usize,
    fracture_pairs: &[[i32; 2]],
) -> (Vec<i32>, Vec<i32>) {
    let n = dofs.p_range(rank).1 + dofs.pf_range(rank).1;
    let first = dofs.p_split_first(rank);
    crate::system::count_pattern((first, first + n), dofs.global_size(), 1, |push| {
        for i in first..first + n {
            push(i as i32, &[i as i32]);
        }
        let pairs = tpfa
            .faces
            .iter()
            .map(|f| [dofs.p(f.cells[0]), dofs.p(f.cells[1])])
            .chain(fracture_pairs.iter().copied());
        for [a, b] in pairs {
            let (sa, sb) = (dofs.p_split_of_global(a), dofs.p_split_of_global(b));
            if sa >= 0 && sb >= 0 {
                push(sa, &[sb]);
                push(sb, &[sa]);
            }
        }
    })
}

/// Matrix pairs (global DOFs) of the split-node fracture terms: the 8 face DOFs of each fracture
/// cell with each other and with its pressure (F, volume change), and the pressure rows of the
/// DFM connections whose transmissibility depends on openings with the face DOFs of those cells.
fn fracture_face_pairs(
    system: &System,
    fm: &crate::system::FractureMechanics,
    dofs: &DofMap,
) -> Vec<[i32; 2]> {
    use crate::physics::flow::dfm::ConnKind;
    use crate::system::ConnLaw;
    let face_dofs = |k: usize| -> Vec<i32> {
        fm.faces[k]
            .iter()
            .flatten()
            .flat_map(|&v| [dofs.u(v, 0), dofs.u(v, 1)])
            .collect()
    };
    let with_pf = dofs.num_fracture_dofs() > 0;
    let mut out = Vec::new();
    for k in 0..fm.faces.len() {
        let fd = face_dofs(k);
        for &a in &fd {
            for &b in &fd {
                out.push([a, b]);
            }
            if with_pf {
                out.push([a, dofs.pf(k as u32)]);
            }
        }
    }
    if let (Some(cp), Some(fr)) = (
        &fm.coupling,
        system.flow.as_ref().and_then(|f| f.fractures.as_ref()),
    ) {
        for (k, c) in fr.dfm.connections.iter().enumerate() {
            let rows = match c.kind {
                ConnKind::MatrixFracture => [dofs.p(c.a), dofs.pf(c.b)],
                ConnKind::FractureFracture => [dofs.pf(c.a), dofs.pf(c.b)],
            };
            let cells: Vec<u32> = match &cp.connections[k] {
                Some(ConnLaw::MatrixFracture { .. }) => vec![c.b],
                Some(ConnLaw::FractureFracture { group }) => group.clone(),
                None => Vec::new(),
            };
            for g in cells {
                for b in face_dofs(g as usize) {
                    out.extend(rows.iter().map(|&r| [r, b]));
                }
            }
        }
    }
    out
}

/// SNES defaults of scenes with nonlinear physics (applied before the recipe, as defaults).
const NEWTON_DEFAULTS: &str = "-snes_type newtonls
-snes_linesearch_type bt
-snes_rtol 1e-8
-snes_atol 1e-50
-snes_stol 1e-14
-snes_max_it 25
";

/// The built-in recipe of a scene; `fracture_sa`: the scene has split-node fractures and mechanics,
/// and `-fp_fracture_sa` is not 0 (fracture-aware smoothed aggregation on the displacements).
fn default_recipe(mech: bool, flow: bool, fracture_sa: bool) -> &'static str {
    match (mech, flow, fracture_sa) {
        (true, false, false) => "mechanics-amg",
        (true, false, true) => "mechanics-sa",
        (false, true, _) => "flow-default",
        (_, _, false) => "poro-fieldsplit",
        (_, _, true) => "poro-fieldsplit-sa",
    }
}

/// Option that keeps the preconditioner of the "u" split once it is set up.
pub const KEEP_U_PC: &str = "-fieldsplit_u_ksp_reuse_preconditioner";

/// In a coupled scene without contact (`constant_uu`,
/// [`crate::system::System::displacement_rows_constant`]) solved by a field split, the "u"
/// split's preconditioner is set up once for the run ([`KEEP_U_PC`] as a default; `KEEP_U_PC 0`
/// sets it up again with every Jacobian). Its matrix, the u-u block, is the same at every step
/// length and in every state, and so are the displacement rows the assembly keeps
/// (`solver::direct`, `FpFlowRows`). A step-length change, or a Newton iteration of a cubic-law
/// scene, then rebuilds the pressure side alone (the fixed-stress matrix and its AMG), not the
/// aggregation or AMG hierarchy of the displacements (docs/performance.md, "The displacement
/// preconditioner set up once").
fn keep_u_preconditioner(constant_uu: bool) -> Result<(), String> {
    let fieldsplit = Options::get_string("-pc_type")
        .map_err(|e| e.to_string())?
        .is_some_and(|t| t == "fieldsplit");
    if constant_uu && fieldsplit {
        Options::set_default(KEEP_U_PC, "1").map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A barrier at which the ranks that arrive early sleep between polls instead of spinning in MPI
/// (Open MPI busy-waits in a blocking call). On 2 ranks and 2 cores, rank 1 waiting for rank 0's
/// METIS partition would otherwise keep the core that rank 0's METIS thread and scene need.
fn barrier_sleeping(world: &SimpleCommunicator) {
    let mut req = world.immediate_barrier();
    loop {
        match req.test() {
            Ok(_) => return,
            Err(r) => {
                req = r;
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
        }
    }
}

/// Runs one case. PETSc must be initialized on `world`.
pub fn run(world: &SimpleCommunicator, args: &RunArgs) -> Result<Summary, AppError> {
    let t_total = Instant::now();
    let rank = world.rank() as usize;
    let nranks = world.size() as usize;
    let rep = Reporter {
        rank0: rank == 0,
        terminal: std::io::stderr().is_terminal(),
    };
    let stage_mesh = Stage::register("Mesh")?;
    let stage_setup = Stage::register("Setup")?;
    let stage_solve = Stage::register("Solve")?;
    let stage_output = Stage::register("Output")?;

    // Case and mesh.
    stage_mesh.push()?;
    let t0 = Instant::now();
    let case = case::load(&args.case, &args.sets).map_err(|e| AppError::Input(e.to_string()))?;
    let (mech_on, flow_on) = (case.physics.mechanics, case.physics.flow);
    let mesh = build_mesh(&case)?;
    let quality = mesh::mesher::quality(&mesh);
    let t_mesh = t0.elapsed().as_secs_f64();
    Stage::pop()?;
    let case_name = case
        .source
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let out_dir = args.out.clone().unwrap_or_else(|| case.output.dir.clone());

    // Partition and scene. METIS runs on rank 0 in a thread while every rank builds the scene
    // (which does not depend on the partition): on 2 ranks at 1M triangles this hides about 0.5 s of
    // the 0.8 s rank 0 spends partitioning. `partition` counts the part not hidden (waiting for
    // METIS, the broadcast, the ownership); `setup` the scene and the rest.
    stage_setup.push()?;
    let t_setup0 = Instant::now();
    let (owner, scene, t0) = std::thread::scope(|sc| {
        let metis =
            (rank == 0 && nranks > 1).then(|| sc.spawn(|| partition::metis_cells(&mesh, nranks)));
        let scene = scene::build(&case, &mesh);
        let t0 = Instant::now();
        let owner = match metis {
            Some(h) => h
                .join()
                .unwrap_or_else(|_| Err("the METIS partitioning thread panicked".into())),
            None if rank == 0 => partition::metis_cells(&mesh, nranks),
            None => Ok(vec![0u32; mesh.num_cells()]),
        };
        (owner, scene, t0)
    });
    let mut owner = owner.map_err(AppError::Run)?;
    if nranks > 1 {
        barrier_sleeping(world);
    }
    world.process_at_rank(0).broadcast_into(&mut owner[..]);
    let part = Partition::from_cell_owner(&mesh, nranks, owner);
    let t_partition = t0.elapsed().as_secs_f64();

    // Scene, DOFs, system.
    let Scene {
        mut mech,
        mut flow,
        mut plates,
        plate_forces,
        exact,
        notes,
    } = scene.map_err(AppError::Input)?;
    for n in &notes {
        rep.say(n);
    }
    // Fractures with mechanics: the displacement lives on the split mesh (one node per copy), with
    // the same triangles, so the cell partition carries over.
    let split = match (&mut mech, case.fractures.is_empty()) {
        (Some(m), false) => Some(
            crate::fracture::mechanics::build_split(&case, &mesh, m, &mut plates, flow.as_ref())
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
    let mesh_geo = &mesh;
    let mesh: &Mesh = split_mesh.as_ref().unwrap_or(&mesh);
    let part = if split_mesh.is_some() {
        Partition::from_cell_owner(mesh, nranks, part.cell_owner.clone())
    } else {
        part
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
    let dofs = DofMap::with_fractures(
        &part,
        Fields {
            displacement: mech_on,
            pressure: flow_on,
        },
        &plates,
        &fracture_owner,
    );
    // Fracture cells as lines: on the split mesh, through the `+` copies.
    let fracture_lines: Vec<[u32; 2]> = match &fmech {
        Some(fm) => fm.faces.iter().map(|f| f[0]).collect(),
        None => flow
            .as_ref()
            .and_then(|f| f.fractures.as_ref())
            .map(|fr| fr.dfm.fracture_cells.iter().map(|c| c.0).collect())
            .unwrap_or_default(),
    };
    let fracture_apertures: Vec<f64> = flow
        .as_ref()
        .and_then(|f| f.fractures.as_ref())
        .map(|fr| {
            fr.dfm
                .fracture_volume
                .iter()
                .zip(&fr.dfm.fracture_length)
                .map(|(v, l)| v / l)
                .collect()
        })
        .unwrap_or_default();
    if let Some(m) = &mut mech {
        m.point_forces = plate_forces
            .iter()
            .enumerate()
            .map(|(k, &f)| (dofs.plate_dof(k), f))
            .collect();
    }
    let d_matrix = mech.as_ref().map(|m| m.d);
    let centres: Option<Vec<[f64; 2]>> = flow.as_ref().map(|f| f.tpfa.cell_centres.clone());
    let p0 = case.flow.initial_pressure;
    let biot = if mech_on && flow_on {
        case.material.biot_coefficient
    } else {
        0.0
    };
    let dirichlet = mech.as_ref().map(|m| m.dirichlet.clone());
    let dirichlet_exact = mech
        .as_ref()
        .map(|m| m.dirichlet_exact.clone())
        .unwrap_or_default();
    let system = System::with_fracture_mechanics(mesh, &dofs, &part, rank, mech, flow, fmech);
    crate::singular::check(&case, mesh_geo, &system, &plates).map_err(AppError::Input)?;
    let contact = system.has_contact();
    let nonlinear = contact
        || system.fmech.as_ref().is_some_and(|fm| {
            fm.coupling
                .as_ref()
                .is_some_and(|c| c.cubic.iter().any(|&b| b))
        });

    // PETSc objects.
    let fracture_sa =
        mech_on && system.fmech.is_some() && solver::sa::enabled().map_err(AppError::Input)?;
    let recipe = default_recipe(mech_on, flow_on, fracture_sa);
    if nonlinear {
        // Nonlinear physics (cubic law from the opening, contact): Newton with a backtracking line
        // search instead of the recipes' single linear solve; the user's options still win.
        if contact {
            // Penalty contact switches its active set between iterations; the backtracking search
            // then takes ever shorter steps (measured: 25 iterations, residual / 2.6, on
            // cases/stress/contact-compressed.toml), while full steps converge in 3 to 4.
            Options::set_default("-snes_linesearch_type", "basic")
                .map_err(|e| AppError::Run(e.to_string()))?;
        }
        Options::apply_defaults_text(NEWTON_DEFAULTS).map_err(|e| AppError::Run(e.to_string()))?;
        // Every recipe file says `-snes_type ksponly` (one linear solve: right for linear scenes).
        // Given with `-options_file`, it would win over the defaults above and a nonlinear step
        // would end after one linear solve, unconverged but reported as converged.
        let ksponly =
            Options::get_string("-snes_type").map_err(|e| AppError::Run(e.to_string()))?;
        if ksponly.as_deref() == Some("ksponly") {
            Options::set("-snes_type", "newtonls").map_err(|e| AppError::Run(e.to_string()))?;
            rep.say("note: the scene is nonlinear (contact or cubic law): `-snes_type ksponly` from the options is replaced by `newtonls` (Newton), since one linear solve would not converge a step");
        }
    }
    let frame_band = solver::frame::configure(mech_on && flow_on && system.fmech.is_some())
        .map_err(AppError::Input)?;
    solver::apply_recipe(recipe).map_err(AppError::Run)?;
    keep_u_preconditioner(system.displacement_rows_constant()).map_err(AppError::Run)?;
    let (lo, hi) = dofs.range(rank);
    let nlocal = hi - lo;
    let bs = if mech_on && !flow_on { 2 } else { 1 };
    let fracture_pairs: Vec<[i32; 2]> =
        match system.flow.as_ref().and_then(|f| f.fractures.as_ref()) {
            Some(fr) => fr
                .dfm
                .connections
                .iter()
                .map(|c| match c.kind {
                    crate::physics::flow::dfm::ConnKind::MatrixFracture => {
                        [dofs.p(c.a), dofs.pf(c.b)]
                    }
                    crate::physics::flow::dfm::ConnKind::FractureFracture => {
                        [dofs.pf(c.a), dofs.pf(c.b)]
                    }
                })
                .chain((0..dofs.num_fracture_dofs() as u32).map(|f| [dofs.pf(f), dofs.pf(f)]))
                .collect(),
            None => Vec::new(),
        };
    // The first direct assembly creates the matrices on a pattern of its own
    // (`solver::direct`): they need no preallocation from the mesh graph then.
    let direct =
        solver::first_assembly_makes_pattern().map_err(|e| AppError::Run(e.to_string()))?;
    let replaced = |kind: &str| direct && solver::coo::coo_supported(kind);
    let mut jac = Mat::new_square(world, "", nlocal, bs, |kind| {
        if replaced(kind) {
            return (vec![0; nlocal / bs], vec![0; nlocal / bs]);
        }
        let mut extra_pairs = fracture_pairs.clone();
        if let Some(fm) = &system.fmech {
            extra_pairs.extend(fracture_face_pairs(&system, fm, &dofs));
        }
        preallocation(
            mesh,
            &dofs,
            system.flow.as_ref().map(|f| &f.tpfa),
            rank,
            bs,
            &extra_pairs,
        )
    })?;
    let mut x = Vector::mpi(world, nlocal)?;
    if bs == 2 {
        x.set_block_size(2)?;
    }
    let mut r = x.duplicate()?;
    let (u_first, u_count) = dofs.u_range(rank);
    let (p_first, p_count) = dofs.p_range(rank);
    let mut near_null = None;
    if mech_on {
        let mut coords = Vector::mpi(world, u_count)?;
        coords.set_block_size(2)?;
        {
            let mut cv = coords.view_mut()?;
            for v in part.owned_nodes(rank) {
                for c in 0..2 {
                    let g = dofs.u(v, c) as usize;
                    if g >= u_first && g < u_first + u_count && dofs.u(v, 0) as usize + c == g {
                        cv[g - u_first] = mesh.points[v as usize][c];
                    }
                }
            }
            if rank == 0 {
                for (k, pl) in plates.iter().enumerate() {
                    let n = pl.nodes.len().max(1) as f64;
                    let cx = pl
                        .nodes
                        .iter()
                        .map(|&v| mesh.points[v as usize][0])
                        .sum::<f64>()
                        / n;
                    let cy = pl
                        .nodes
                        .iter()
                        .map(|&v| mesh.points[v as usize][1])
                        .sum::<f64>()
                        / n;
                    let g = dofs.plate_dof(k) as usize - pl.comp - u_first;
                    cv[g] = cx;
                    cv[g + 1] = cy;
                }
            }
        }
        let ns = NullSpace::rigid_body(&coords)?;
        if !flow_on {
            jac.set_near_null_space(&ns)?;
        }
        near_null = Some(ns);
    }
    // Initial state: prescribed displacements, initial pressure.
    let mut owned_dirichlet = Vec::new();
    // Entries of owned_dirichlet that follow a time-dependent exact solution: (index, node, comp).
    let mut moving_bc: Vec<(usize, u32, usize)> = Vec::new();
    let time_dependent_bc = exact.as_ref().is_some_and(|e| e.time_dependent_boundary());
    {
        let mut xv = x.view_mut()?;
        xv.iter_mut().for_each(|v| *v = 0.0);
        if let Some(dir) = &dirichlet {
            for v in part.owned_nodes(rank) {
                for c in 0..2 {
                    if let Some(g) = dir[2 * v as usize + c] {
                        let gi = dofs.u(v, c);
                        owned_dirichlet.push((gi, g));
                        xv[gi as usize - lo] = g;
                        if time_dependent_bc && dirichlet_exact[2 * v as usize + c] {
                            moving_bc.push((owned_dirichlet.len() - 1, v, c));
                        }
                    }
                }
            }
        }
        for g in dofs.extra_diagonal(rank) {
            owned_dirichlet.push((g, 0.0));
        }
        let (pf_first, nf_local) = dofs.pf_range(rank);
        for i in (0..p_count)
            .map(|i| p_first + i)
            .chain(pf_first..pf_first + nf_local)
        {
            xv[i - lo] = p0;
        }
    }
    let stats = Rc::new(RefCell::new(CallbackStats::default()));
    let step_state = Rc::new(RefCell::new(StepState::default()));
    let self_comm = SimpleCommunicator::self_comm();
    let mut gather = Gather::new(&self_comm, &system.layout.global, &x)?;
    step_state.borrow_mut().dirichlet = owned_dirichlet.clone();
    let mut callbacks = Callbacks::new(
        &self_comm,
        &system,
        &x,
        !nonlinear,
        step_state.clone(),
        stats.clone(),
    )?;
    // Fixed-stress preconditioning matrix for the Schur complement of the "p" split:
    // A_pp + b^2 / K_dr |cell| (K_dr = lambda + mu, the plane-strain drained bulk modulus), unless the
    // user chose another Schur preconditioner.
    let mut schur_pre = None;
    let schur = Options::get_string("-pc_fieldsplit_type")?.as_deref() == Some("schur");
    if mech_on && flow_on && schur && !Options::has("-pc_fieldsplit_schur_precondition")? {
        let d = d_matrix.expect("mechanics");
        let k_dr = 0.5 * (d[(0, 0)] + d[(0, 1)]);
        let coef = fixed_stress_scale()? * biot * biot / k_dr;
        let n = dofs.p_range(rank).1 + dofs.pf_range(rank).1;
        let sp = Mat::new_square(world, "fs_", n, 1, |kind| {
            if replaced(kind) {
                return (vec![0; n], vec![0; n]);
            }
            let tpfa = &system.flow.as_ref().expect("flow").tpfa;
            pressure_preallocation(tpfa, &dofs, rank, &fracture_pairs)
        })?;
        schur_pre = Some(sp.share()?);
        callbacks.schur_pre = Some((sp, coef));
    }
    let fpframe_named = Options::names_pc_type("fpframe")?;
    if let (Some(fm), true) = (&system.fmech, fpframe_named) {
        // The rotation of PC type fpframe (solver/frame.rs), in the numbering of the u DOFs, only
        // when some option (or `-fp_fracture_frame_pc 1`'s recipe) asks for that PC.
        let d = dirichlet.as_deref();
        solver::frame::install(world, mesh, fm, &dofs, &part, frame_band, d)
            .map_err(AppError::Run)?;
    }
    if mech_on && Options::names_pc_type("fpsa")? {
        // The aggregates of PC type fpsa (solver/sa.rs), only when some option asks for that PC.
        let limits = solver::sa::limits().map_err(AppError::Input)?;
        let t_sa = Instant::now();
        let sizes =
            solver::sa::install(world, mesh, &dofs, &part, limits).map_err(AppError::Run)?;
        if rank == 0 && Options::has("-fp_sa_view")? {
            let t = t_sa.elapsed().as_secs_f64();
            println!("fpsa: unknowns per level {sizes:?}, aggregates built in {t:.3} s");
        }
    }
    let mut snes = Snes::new(world, "", Box::new(callbacks), &r, &jac)?;
    snes.set_from_options()?;
    let mut is_keep = Vec::new();
    if mech_on && flow_on {
        let pc = snes.ksp()?.pc()?;
        let mut is_u = IndexSet::stride(world, u_count, u_first)?;
        is_u.set_block_size(2)?;
        if let Some(ns) = &near_null {
            compose_near_null_space(&is_u, ns)?;
        }
        let is_p = IndexSet::stride(world, p_count + dofs.pf_range(rank).1, p_first)?;
        pc.field_split_set_is("u", &is_u)?;
        pc.field_split_set_is("p", &is_p)?;
        if let Some(sp) = &schur_pre {
            pc.field_split_set_schur_pre_user(sp)?;
        }
        is_keep.push(is_u);
        is_keep.push(is_p);
    }
    Stage::pop()?;

    let t_setup = t_setup0.elapsed().as_secs_f64() - t_partition;

    // Time loop.
    let mut stepper = crate::stepping::Stepper::new(&case.time, !flow_on);
    let outputs: Vec<f64> = case.time.output_times.clone();
    let t_end = case.time.end;
    let is_output = |t: f64| -> bool {
        t == t_end
            || outputs.is_empty()
            || outputs
                .iter()
                .any(|&o| (o - t).abs() <= 1e-12 * t.abs().max(1.0))
    };
    let mut summary = Summary::new(&case_name, case.title.as_deref().unwrap_or(&case_name));
    let mut pvd = Pvd::new(out_dir.join(format!("{case_name}.pvd")));
    if rank == 0 {
        std::fs::create_dir_all(&out_dir).map_err(|e| {
            AppError::Run(format!(
                "cannot create output directory `{}`: {e}; pass --out DIR",
                out_dir.display()
            ))
        })?;
    }
    let mut t_solve = 0.0;
    let mut t_output = 0.0;
    let mut out_index = 0usize;
    let mut reasons = Vec::new();
    let mut qoi_history: Vec<(f64, BTreeMap<String, f64>)> = Vec::new();
    let mut final_residual = 0.0;
    #[derive(Default)]
    struct Balance {
        per_cell: f64,
        global: f64,
        floor: f64,
        explained: f64,
        cells_above_target: u64,
    }
    let mut mass_balance = Balance::default();
    let mass_balance_full = Options::has("-fp_mass_balance")?;
    // Newton and Krylov iterations of failed (cut) attempts.
    let mut failed_iterations = (0usize, 0usize);
    // Mass-balance refinement (linear scenes): a converged step whose flow rows balance worse than
    // max|R_i| / max S_i <= tol gets up to `corrections` further solves from its state. Nonlinear
    // scenes are left to Newton's own tolerances (a further Newton solve from a converged state
    // stops at once).
    let balance_tol = option_f64("-fp_mass_balance_tol", DEFAULT_BALANCE_TOL)?;
    let balance_corrections = option_f64("-fp_mass_balance_corrections", 3.0)? as usize;
    // The balance at which a correction last gained less than a digit (the round-off level of the
    // scene): later steps are refined only when they are well above it.
    let mut balance_floor = 0.0f64;
    let mut corrections = Correction::default();

    // One solve of a step of length dt from the current state; returns (newton, krylov) or None on failure.
    let mut solve_step = |dt: f64,
                          t_end: f64,
                          x: &mut Vector,
                          snes: &mut Snes,
                          gather: &mut Gather|
     -> Result<Option<(usize, usize, f64)>, AppError> {
        let old = gather.values(x)?;
        {
            let mut st = step_state.borrow_mut();
            st.dt = dt;
            st.time = t_end;
            st.x_old = old;
            if !moving_bc.is_empty() {
                // Boundary values at the end of the step, also put into the initial guess so that the
                // symmetric elimination of the constrained rows stays exact.
                let ex = exact
                    .as_ref()
                    .expect("time-dependent boundary values need the exact solution");
                let mut xv = x.view_mut()?;
                for &(k, v, c) in &moving_bc {
                    let g = ex.displacement(mesh.points[v as usize], t_end)[c];
                    st.dirichlet[k].1 = g;
                    xv[st.dirichlet[k].0 as usize - lo] = g;
                }
            }
        }
        let backup = x.duplicate()?;
        let mut backup = backup;
        backup.copy_from(x)?;
        let (report, res) = timed_solve(snes, x, &mut r, stage_solve, &mut t_solve)?;
        let report = report?;
        let ksp_reason = snes.ksp()?.converged_reason()?;
        reasons.push(format!("SNES {} / KSP {}", report.reason, ksp_reason));
        if !report.converged || ksp_reason.starts_with("DIVERGED") || !res.is_finite() {
            failed_iterations.0 += report.newton_iterations;
            failed_iterations.1 += report.krylov_iterations;
            x.copy_from(&backup)?;
            return Ok(None);
        }
        let (mut newton, mut krylov, mut res) =
            (report.newton_iterations, report.krylov_iterations, res);
        // This rank's mass balance at the final x, when the refinement computed it.
        let mut balance_final = None;
        if system.flow.is_some() && !nonlinear && balance_tol > 0.0 && balance_corrections > 0 {
            let mut mb = balance_at(&system, gather, x, &r, &step_state.borrow(), false)?;
            let (mut g, max_s) = global_balance(world, &mb);
            if g > balance_tol.max(10.0 * balance_floor) {
                // At the round-off of the unknowns already: remember it, do not solve again.
                let floor = rounding_floor(&system, world, snes, x, &r, max_s)?;
                if g <= 10.0 * floor {
                    balance_floor = balance_floor.max(g);
                    corrections.skipped += 1;
                }
            }
            let mut k = 0;
            while g > balance_tol.max(10.0 * balance_floor) && k < balance_corrections {
                backup.copy_from(x)?;
                let (rep, rn) = timed_solve(snes, x, &mut r, stage_solve, &mut t_solve)?;
                k += 1;
                let rep = rep?;
                corrections.solves += 1;
                newton += rep.newton_iterations;
                krylov += rep.krylov_iterations;
                let next = if rep.converged && rn.is_finite() {
                    let m = balance_at(&system, gather, x, &r, &step_state.borrow(), false)?;
                    Some((global_balance(world, &m).0, m))
                } else {
                    None
                };
                let Some((g_new, m_new)) = next.filter(|(g_new, _)| *g_new <= g) else {
                    // Worse (or failed): keep the state before this correction.
                    x.copy_from(&backup)?;
                    snes.residual_norm(x, &mut r)?;
                    balance_floor = balance_floor.max(g);
                    break;
                };
                mb = m_new;
                res = rn;
                let stalled = g_new > 0.1 * g;
                g = g_new;
                if stalled {
                    // Less than a digit gained: the balance is at the round-off of the scene.
                    balance_floor = balance_floor.max(g);
                    break;
                }
            }
            if k > 0 {
                corrections.steps += 1;
            }
            corrections.worst = corrections.worst.max(g);
            balance_final = Some(mb);
        }
        // Local mass balance of every cell at the converged state (r holds the residual at x): the
        // largest |R_i| / sum_k |r_ik| over cells and steps, and max |R| / max sum |r| for comparison;
        // flow-only scenes, or every flow scene with `-fp_mass_balance`, which adds the resolution
        // floor (a Jacobian evaluation per step). Without the floor, the refinement's figures at
        // this x are the same.
        if system.flow.is_some() && (mass_balance_full || system.mech.is_none()) {
            let mb = match balance_final.filter(|_| !mass_balance_full) {
                Some(mb) => mb,
                None => balance_at(
                    &system,
                    gather,
                    x,
                    &r,
                    &step_state.borrow(),
                    mass_balance_full,
                )?,
            };
            let local = [
                mb.per_cell,
                mb.max_residual,
                mb.max_scale,
                mb.floor,
                mb.explained,
            ];
            let mut g = [0.0; 5];
            world.all_reduce_into(&local[..], &mut g[..], SystemOperation::max());
            let mut above = 0u64;
            world.all_reduce_into(&mb.cells_above_target, &mut above, SystemOperation::sum());
            mass_balance.per_cell = mass_balance.per_cell.max(g[0]);
            if g[2] > 0.0 {
                mass_balance.global = mass_balance.global.max(g[1] / g[2]);
            }
            mass_balance.floor = mass_balance.floor.max(g[3]);
            mass_balance.explained = mass_balance.explained.max(g[4]);
            mass_balance.cells_above_target += above;
        }
        Ok(Some((newton, krylov, res)))
    };

    let mut step_index = 0usize;
    let record = |t: f64,
                  fs: &Fieldset,
                  summary: &mut Summary,
                  qh: &mut Vec<(f64, BTreeMap<String, f64>)>| {
        if let Some(ex) = &exact {
            let mut errs =
                compute_errors(world, mesh, &system.cells, ex, fs, d_matrix.as_ref(), p0, t);
            if let Some(e) = opening_error(mesh, &system, fs, ex) {
                errs.insert("opening_l2_rel".into(), e);
            }
            summary.error_history.push(ErrorRecord {
                time: t,
                errors: errs.clone(),
            });
            summary.errors = errs;
        }
        let mut q = quantities(
            mesh,
            fs,
            d_matrix.as_ref(),
            exact.as_ref(),
            centres.as_deref(),
            p0,
            t,
        );
        if let Some(f) = &system.flow {
            q.extend(boundary_inflows(mesh, f, fs));
            q.extend(fracture_well_rates(f, fs));
        }
        if !fs.u.is_empty() {
            let uy = fs.u.iter().fold(0.0f64, |a, u| a.max(u[1].abs()));
            let ux = fs.u.iter().fold(0.0f64, |a, u| a.max(u[0].abs()));
            q.insert("displacement_y_max_abs".into(), uy);
            q.insert("displacement_x_max_abs".into(), ux);
        }
        if let Some(fm) = &system.fmech {
            let wmax = face_jumps(fm, fs)
                .iter()
                .flat_map(|(w, _)| *w)
                .fold(f64::NEG_INFINITY, f64::max);
            if wmax.is_finite() {
                q.insert("opening_max".into(), wmax);
            }
            if let Some(Exact::Sneddon {
                half_length, scale, ..
            }) = &exact
            {
                q.insert("opening_max_exact".into(), scale * half_length);
            }
        }
        if let (Some(Exact::FractureFlow { inflow }), Some(qin)) = (&exact, q.get("inflow_left")) {
            let rel = (qin - inflow).abs() / inflow.abs();
            summary.errors.insert("flux_rel".into(), rel);
            if let Some(r) = summary.error_history.last_mut().filter(|r| r.time == t) {
                r.errors.insert("flux_rel".into(), rel);
            }
            q.insert("inflow_exact".into(), *inflow);
        }
        qh.push((t, q));
    };
    // The cells of the line samples' points are found through one bucket grid for the whole run
    // (rank 0 writes; the mesh does not change).
    let line_locator =
        (rank == 0 && !case.output.lines.is_empty()).then(|| crate::mesh::CellLocator::new(mesh));
    // Writes one output time (every rank: collective) inside the Output stage and counts its time.
    let emit = |t: f64,
                fs: &Fieldset,
                pvd: &mut Pvd,
                index: &mut usize,
                elapsed: &mut f64|
     -> Result<(), AppError> {
        stage_output.push()?;
        let t0 = Instant::now();
        write_output(
            world,
            &out_dir,
            &case_name,
            *index,
            t,
            mesh,
            &part,
            fs,
            d_matrix.as_ref(),
            biot,
            p0,
            exact.as_ref(),
            (&fracture_lines, &|| {
                fracture_cell_data(&system, fs, &fracture_apertures)
            }),
            line_locator
                .as_ref()
                .map(|loc| (&case.output.lines[..], loc)),
            pvd,
        )?;
        *index += 1;
        *elapsed += t0.elapsed().as_secs_f64();
        Stage::pop()?;
        Ok(())
    };
    if mech_on && flow_on {
        // Undrained response to the load applied at t = 0: a step of zero length (no flow).
        rep.progress("step 0 (undrained, t = 0) ...");
        match solve_step(0.0, 0.0, &mut x, &mut snes, &mut gather)? {
            Some((n, k, res)) => {
                summary.record_step(n as u64, k as u64);
                final_residual = res;
            }
            None => return Err(AppError::Run(format!("the undrained step at t = 0 did not converge ({}); try -options_file petsc-options/poro-direct.opts", reasons.last().cloned().unwrap_or_default()))),
        }
        let fs = gather_fields(world, mesh, &part, &dofs, rank, &x)?;
        record(0.0, &fs, &mut summary, &mut qoi_history);
        if case.output.vtu {
            emit(0.0, &fs, &mut pvd, &mut out_index, &mut t_output)?;
        }
    }
    let failure: Option<String> = 'time: {
        let mut newton = 0;
        let mut krylov = 0;
        while !stepper.done() {
            let t_start = stepper.time();
            let step = stepper.propose();
            let (step_dt, step_end) = if flow_on {
                (step, t_start + step)
            } else {
                (0.0, t_end)
            };
            match solve_step(step_dt, step_end, &mut x, &mut snes, &mut gather)? {
                Some((n, kr, res)) => {
                    newton += n;
                    krylov += kr;
                    final_residual = res;
                    let acc = stepper.accept(step, n, kr);
                    if flow_on {
                        summary.dt_history.push(step);
                    }
                    if !acc.closes_step {
                        continue;
                    }
                    step_index += 1;
                    summary.record_step(newton as u64, krylov as u64);
                    let of = stepper
                        .planned_steps()
                        .map(|n| format!("/{n}"))
                        .unwrap_or_default();
                    rep.progress(&format!(
                        "step {step_index}{of}: t = {:.4e} s, dt = {step:.3e} s, Newton {newton}, Krylov {krylov}, |R| = {final_residual:.3e}",
                        acc.t
                    ));
                    newton = 0;
                    krylov = 0;
                    let output_now =
                        acc.on_target && is_output(acc.t) || !acc.on_target && outputs.is_empty();
                    if exact.is_some() || output_now {
                        let fs = gather_fields(world, mesh, &part, &dofs, rank, &x)?;
                        record(acc.t, &fs, &mut summary, &mut qoi_history);
                        if case.output.vtu && output_now {
                            emit(acc.t, &fs, &mut pvd, &mut out_index, &mut t_output)?;
                        }
                    }
                    if step_index >= case::MAX_STEPS && !stepper.done() {
                        break 'time Some(format!(
                            "stopped at t = {:e} s after {step_index} steps, the most a run may take; increase time.dt_min or time.grow; outputs written so far are kept in {}",
                            acc.t,
                            out_dir.display()
                        ));
                    }
                }
                None => {
                    if let Err(g) = stepper.reject(step) {
                        break 'time Some(format!(
                            "step {} from t = {:e} s (dt = {:e} s) failed after {} step cuts ({}): {}; outputs written so far are kept in {}",
                            step_index + 1,
                            g.t,
                            g.dt,
                            g.cuts,
                            reasons.last().cloned().unwrap_or_default(),
                            g.why,
                            out_dir.display()
                        ));
                    }
                    rep.progress(&format!(
                        "  step cut: retrying from t = {t_start:e} s with dt = {:e} s",
                        stepper.propose()
                    ));
                }
            }
        }
        None
    };
    summary.step_cuts = stepper.total_cuts as u64;
    summary.failed_newton_iterations = failed_iterations.0 as u64;
    summary.failed_krylov_iterations = failed_iterations.1 as u64;
    let pc_setup = petsc::event_time("PCSetUp", stage_solve).unwrap_or(0.0);

    let (nu, np) = dofs.field_counts();
    if mech_on {
        summary.dofs.insert("u".into(), nu as u64);
    }
    if flow_on {
        summary.dofs.insert("p".into(), np as u64);
    }
    if dofs.num_fracture_dofs() > 0 {
        summary
            .dofs
            .insert("pf".into(), dofs.num_fracture_dofs() as u64);
    }
    summary.ranks = nranks as u32;
    if let Some((_, q)) = qoi_history.last() {
        summary.qoi = q.clone();
    }
    summary.qoi.insert("residual_norm".into(), final_residual);
    if flow_on && (mass_balance_full || !mech_on) {
        let mb = &mass_balance;
        let full = [
            ("mass_balance_floor_rel", mb.floor),
            ("mass_balance_explained", mb.explained),
        ];
        for (key, v) in [
            ("mass_balance_max_rel", mb.per_cell),
            ("mass_balance_global_rel", mb.global),
            (
                "mass_balance_cells_above_1e-12",
                mb.cells_above_target as f64,
            ),
        ]
        .into_iter()
        .chain(full.into_iter().filter(|_| mass_balance_full))
        {
            summary.qoi.insert(key.into(), v);
        }
    }
    if flow_on && !nonlinear && balance_tol > 0.0 {
        // Mass-balance refinement (`-fp_mass_balance_tol`): how often it acted, and the worst
        // global balance of the flow rows after it over the steps.
        for (key, v) in [
            ("mass_balance_refined_steps", corrections.steps as f64),
            ("mass_balance_refinement_solves", corrections.solves as f64),
            (
                "mass_balance_at_round_off_steps",
                corrections.skipped as f64,
            ),
            ("mass_balance_global_refined", corrections.worst),
        ] {
            summary.qoi.insert(key.into(), v);
        }
    }
    summary.qoi_history = qoi_history
        .into_iter()
        .map(|(time, values)| ErrorRecord {
            time,
            errors: values,
        })
        .collect();
    let s = stats.borrow();
    summary.add_time("mesh", t_mesh);
    summary.add_time("partition", t_partition);
    summary.add_time("setup", t_setup);
    summary.add_time("assembly", s.jacobian_time + s.residual_time);
    summary.add_time("preconditioner_setup", pc_setup);
    summary.add_time(
        "solve",
        (t_solve - s.jacobian_time - s.residual_time - pc_setup).max(0.0),
    );
    summary.add_time("output", t_output);
    summary.add_time("total", t_total.elapsed().as_secs_f64());
    summary.jacobian_assemblies = s.jacobian_assemblies as u64;
    summary.mesh = MeshInfo {
        cells: mesh_geo.num_cells() as u64,
        nodes: mesh_geo.num_nodes() as u64,
        min_angle_deg: quality.min_angle_deg,
        h_max: quality.max_edge,
    };
    summary.solver.converged_reasons = reasons;
    summary
        .solver
        .recipes
        .insert("default".into(), format!("{recipe} (built-in)"));
    if let Some(note) = solver::sa::direct_note() {
        summary.solver.recipes.insert("fpsa".into(), note);
    }
    summary.solver.options_files = args.options_files.clone();
    if let Some(msg) = &failure {
        summary.status = msg.clone();
    }
    if rank == 0 {
        summary.write(&out_dir.join("summary.json")).map_err(|e| {
            AppError::Run(format!(
                "cannot write {}: {e}",
                out_dir.join("summary.json").display()
            ))
        })?;
    }
    if let Some(msg) = failure {
        drop(snes);
        drop(is_keep);
        return Err(AppError::Run(msg));
    }
    let mut dof_text = format!("{nu} u");
    if flow_on {
        dof_text = if mech_on {
            format!("{nu} u + {np} p")
        } else {
            format!("{np} p")
        };
    }
    rep.say(&format!(
        "{case_name}: {} cells, {dof_text} DOFs on {} rank(s); {} step(s), Newton {} Krylov {}; wall {:.3} s",
        mesh.num_cells(),
        nranks,
        summary.steps,
        summary.newton_iterations,
        summary.krylov_iterations,
        t_total.elapsed().as_secs_f64()
    ));
    for (k, v) in &summary.errors {
        rep.say(&format!("  {k} = {v:.6e}"));
    }
    rep.say(&format!("  results in {}", out_dir.display()));
    drop(snes);
    drop(is_keep);
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_points_keeps_the_used_points_in_mesh_order() {
        let cells = [[4u32, 2, 7], [7, 2, 5]];
        let (used, local) = compact_points(9, cells.iter().copied());
        assert_eq!(used, [2, 4, 5, 7]);
        assert_eq!(local, [[1, 0, 3], [3, 0, 2]]);
        for (c, l) in cells.iter().zip(&local) {
            assert_eq!(*c, l.map(|i| used[i as usize]));
        }
        let (used, local) = compact_points::<2>(3, std::iter::empty());
        assert!(used.is_empty() && local.is_empty());
    }
}
