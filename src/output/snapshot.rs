//! One output time: the matrix VTU (one file on one rank; on several, every rank's piece of its own
//! cells and rank 0's `.pvtu`), the fracture VTU, the line samples and the PVD index that lists
//! them. Collective: every rank returns the same success or failure.

use super::fields::Fieldset;
use super::fracture_vtu::{fracture_cell_data, CellArray};
use super::line_sample::write_line_sample;
use super::pvd::Pvd;
use super::vtu::{write_pvtu, write_vtu, CellsRef, FieldData, VtuPiece};
use crate::case::SampleLine;
use crate::error::AppError;
use crate::mesh::{CellLocator, Mesh};
use crate::partition::Partition;
use crate::physics::mechanics;
use crate::scene::Exact;
use crate::system::System;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What every output time of a run shows, besides the fields.
pub struct Scene<'a> {
    /// The mesh of the fields (the split mesh with fracture mechanics).
    pub mesh: &'a Mesh,
    pub part: &'a Partition,
    /// Plane-strain elasticity matrix (with mechanics).
    pub d: Option<&'a nalgebra::Matrix3<f64>>,
    pub biot: f64,
    /// Initial pressure (Pa).
    pub p0: f64,
    pub exact: Option<&'a Exact>,
    pub system: &'a System<'a>,
    /// Fracture cells as lines of `mesh`, and the apertures of the flow's fracture cells.
    pub fracture_lines: &'a [[u32; 2]],
    pub fracture_apertures: &'a [f64],
    /// The line samples and the locator of their points' cells (rank 0 only).
    pub lines: Option<(&'a [SampleLine], &'a CellLocator)>,
}

/// The output series of a run: its directory, file stem, PVD index and the next output number.
pub struct Series {
    pub dir: PathBuf,
    pub case_name: String,
    pub pvd: Pvd,
    /// Number of the next output time.
    pub index: usize,
    /// Wall time spent writing (s).
    pub elapsed: f64,
}

impl Series {
    pub fn new(dir: PathBuf, case_name: String) -> Series {
        let pvd = Pvd::new(dir.join(format!("{case_name}.pvd")));
        Series {
            dir,
            case_name,
            pvd,
            index: 0,
            elapsed: 0.0,
        }
    }

    /// Writes the output of time `t` (every rank: collective) and counts its time.
    pub fn write(
        &mut self,
        world: &SimpleCommunicator,
        t: f64,
        fs: &Fieldset,
        scene: &Scene,
    ) -> Result<(), AppError> {
        let t0 = Instant::now();
        write_output(
            world,
            &self.dir,
            &self.case_name,
            self.index,
            t,
            scene,
            fs,
            &mut self.pvd,
        )?;
        self.index += 1;
        self.elapsed += t0.elapsed().as_secs_f64();
        Ok(())
    }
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
    scene: &Scene,
    fs: &Fieldset,
    pvd: &mut Pvd,
) -> Result<(), AppError> {
    let mesh = scene.mesh;
    let (rank, nranks) = (world.rank() as usize, world.size() as usize);
    let pieces = nranks > 1;
    // The cells and points of this rank's file: the whole mesh on one rank, its own cells (and the
    // points they use) on several.
    let cells: Vec<u32> = if pieces {
        scene.part.owned_cells(rank)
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
    let arrays = MatrixArrays::new(scene, fs, t, &cells, nodes, pieces);
    let piece = arrays.piece(triangles, nodes, &cells);
    let stem = format!("{case_name}_{index:04}");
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
    let res = if rank == 0 {
        let names = Names {
            dir,
            case_name,
            stem: &stem,
            file: &file,
            index,
        };
        rank0_files(&names, nranks, t, scene, fs, &piece, pvd)
    } else {
        Ok(())
    };
    agree(world, &format!("the output at t = {t:e} s"), res)
}

fn cannot(path: &Path, e: std::io::Error) -> AppError {
    AppError::Run(format!("cannot write {}: {e}", path.display()))
}

/// The names of one output time's files.
struct Names<'a> {
    dir: &'a Path,
    case_name: &'a str,
    /// `NAME_TTTT`.
    stem: &'a str,
    /// The matrix file: `NAME_TTTT.vtu` or `NAME_TTTT.pvtu`.
    file: &'a str,
    index: usize,
}

/// Rank 0's files of one output time: the matrix file (or the .pvtu of the pieces), the line
/// samples, the fracture VTU and the updated PVD.
fn rank0_files(
    names: &Names,
    nranks: usize,
    t: f64,
    scene: &Scene,
    fs: &Fieldset,
    piece: &VtuPiece,
    pvd: &mut Pvd,
) -> Result<(), AppError> {
    let (dir, stem, mesh) = (names.dir, names.stem, scene.mesh);
    let pieces = nranks > 1;
    let path = dir.join(names.file);
    if pieces {
        let sources: Vec<String> = (0..nranks)
            .map(|r| format!("{stem}/{}", piece_file(stem, r)))
            .collect();
        write_pvtu(&path, piece, &sources).map_err(|e| cannot(&path, e))?;
    } else {
        write_vtu(&path, piece).map_err(|e| cannot(&path, e))?;
    }
    remove_stale_matrix_files(dir, stem, pieces.then_some(nranks));
    pvd.add(t, names.file, 0);
    if let Some((lines, locator)) = scene.lines {
        for l in lines {
            write_line_sample(dir, names.case_name, names.index, t, mesh, locator, fs, l)?;
        }
    }
    if !scene.fracture_lines.is_empty() {
        // Fracture cells as their own line mesh (only the points they use), in the same time
        // series (part 1).
        let data: Vec<CellArray> = fracture_cell_data(scene.system, fs, scene.fracture_apertures);
        if !data.is_empty() {
            let (used, segments) =
                compact_points(mesh.num_nodes(), scene.fracture_lines.iter().copied());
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
}

/// The point and cell arrays of this rank's matrix file.
struct MatrixArrays<'a> {
    points: Cow<'a, [[f64; 2]]>,
    rank_of: Vec<f64>,
    u: Cow<'a, [[f64; 2]]>,
    p: Cow<'a, [f64]>,
    strain: Vec<[f64; 4]>,
    stress: Vec<[f64; 4]>,
    total: Vec<[f64; 4]>,
    exact_u: Vec<[f64; 2]>,
    err_u: Vec<[f64; 2]>,
    exact_p: Vec<f64>,
}

impl<'a> MatrixArrays<'a> {
    /// The arrays of `cells` and of the points `nodes` (all points without them); `pieces`: this
    /// rank writes a piece of its own cells.
    fn new(
        scene: &Scene<'a>,
        fs: &'a Fieldset,
        t: f64,
        cells: &[u32],
        nodes: Option<&[u32]>,
        pieces: bool,
    ) -> MatrixArrays<'a> {
        let (mesh, part, biot, p0) = (scene.mesh, scene.part, scene.biot, scene.p0);
        let own_cells = pieces.then_some(cells);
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
        if let Some(d) = scene.d {
            u = subset(&fs.u, nodes);
            for &c in cells {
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
            if let Some(ex) = scene.exact {
                exact_u = points.iter().map(|&x| ex.displacement(x, t)).collect();
                err_u = u
                    .iter()
                    .zip(&exact_u)
                    .map(|(a, b)| [a[0] - b[0], a[1] - b[1]])
                    .collect();
            }
        }
        if let Some(ex) = scene.exact {
            if !fs.p.is_empty() {
                exact_p = cells
                    .iter()
                    .map(|&c| ex.pressure(mesh.centroid(c), t).unwrap_or(0.0) + p0)
                    .collect();
            }
        }
        MatrixArrays {
            points,
            rank_of,
            u,
            p,
            strain,
            stress,
            total,
            exact_u,
            err_u,
            exact_p,
        }
    }

    /// The VTU piece of these arrays on `triangles` (numbered in the piece's points); with
    /// `nodes`, the mesh numbers of its points and `cells` as `node_id` and `cell_id`.
    fn piece<'b>(
        &'b self,
        triangles: &'b [[u32; 3]],
        nodes: Option<&'b [u32]>,
        cells: &'b [u32],
    ) -> VtuPiece<'b> {
        let mut point_data = Vec::new();
        if !self.u.is_empty() {
            point_data.push(("displacement", FieldData::Vector2(&self.u)));
            if !self.exact_u.is_empty() {
                point_data.push(("displacement_exact", FieldData::Vector2(&self.exact_u)));
                point_data.push(("displacement_error", FieldData::Vector2(&self.err_u)));
            }
        }
        let mut cell_data = Vec::new();
        if !self.p.is_empty() {
            cell_data.push(("pressure", FieldData::Scalar(&self.p)));
            if !self.exact_p.is_empty() {
                cell_data.push(("pressure_exact", FieldData::Scalar(&self.exact_p)));
            }
        }
        if !self.strain.is_empty() {
            cell_data.push(("strain", FieldData::PlaneTensor(&self.strain)));
            cell_data.push(("effective_stress", FieldData::PlaneTensor(&self.stress)));
            if !self.p.is_empty() {
                cell_data.push(("total_stress", FieldData::PlaneTensor(&self.total)));
            }
        }
        cell_data.push(("rank", FieldData::Scalar(&self.rank_of)));
        if let Some(nodes) = nodes {
            point_data.push(("node_id", FieldData::Ids(nodes)));
            cell_data.push(("cell_id", FieldData::Ids(cells)));
        }
        VtuPiece {
            points: &self.points,
            cells: CellsRef::Triangles(triangles),
            point_data,
            cell_data,
        }
    }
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

// The points used by `cells` (ascending mesh numbers) and the cells renumbered into them.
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
