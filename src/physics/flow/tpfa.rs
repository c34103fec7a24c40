//! Two-point flux connectivity and transmissibilities on a triangle mesh.
//!
//! Units (unit out-of-plane thickness): lengths m, permeability m², cell volumes m² (= m³ per m of
//! thickness), transmissibilities m² (= permeability × edge length / distance; m³ per m of
//! thickness per unit of `λ Δp`, so `λ T Δp` is in m²/s = m³/s per m).
//!
//! # Cell centres
//! A two-point flux `T (p_i − p_j)` is consistent (exact for linear pressure) only when the line
//! joining the two cell centres is orthogonal to the shared face (K-orthogonal for anisotropic K).
//!
//! * [`CellCentre::Circumcentre`]: on a Delaunay mesh both circumcentres of two triangles sharing an
//!   edge lie on the edge's perpendicular bisector, so the scheme is consistent for isotropic
//!   (possibly heterogeneous) permeability. Distances are **signed** distances along the face
//!   normal, `d_i = (m − c_i)·n` (m: edge midpoint, n: unit normal out of cell i, c_i: circumcentre);
//!   `d_i < 0` for a triangle that is obtuse at the corner opposite the edge (its circumcentre lies
//!   beyond the edge). With homogeneous k, `T = A k / (d_i + d_j)`, which equals the harmonic
//!   combination of `α_i = A k / d_i` and `α_j = A k / d_j` but stays finite and positive when one
//!   `d` is zero or negative. With anisotropic K the normal permeability `n·K n` of each cell is
//!   used; TPFA is then only consistent on meshes that are K-orthogonal (not checked).
//! * [`CellCentre::Centroid`] (the report's and Karimi-Fard et al. 2004): `α_i = A (K n·f_i)/D_i`
//!   with `f_i` the unit vector from the centroid to the edge midpoint and `D_i` that distance,
//!   `T = α_i α_j / (α_i + α_j)`. Always defined for isotropic K, but inconsistent on general
//!   triangles; the error does not vanish under refinement.
//!
//! # Cocircular pairs and the distance floor (circumcentres only)
//! Two triangles inscribed in one circle (the two right triangles of a split square, or a
//! non-generic Delaunay configuration) have the *same* circumcentre: `d_i + d_j = 0` and the exact
//! two-point transmissibility is infinite — the consistent scheme would merge the two cells.
//! Instead, every circumcentre distance is floored at a fraction `η` of the centroid-based normal
//! distance of the same face: `d_eff = max(d_i + d_j, η (δ_i + δ_j))` with `δ_i = (m − g_i)·n > 0`
//! (g_i: centroid; δ_i is one third of the triangle's height over that edge). This is
//!
//! * continuous in the geometry (no switch between two different formulas),
//! * bounded: `T ≤ A k / (η (δ_i + δ_j))`, so the matrix stays an M-matrix with a condition number
//!   at most ~1/η worse than on a good mesh,
//! * exact (consistent) on every face whose circumcentres are at least `η (δ_i + δ_j)` apart.
//!
//! On a floored face the pair's pressure difference is off by at most `η (δ_i+δ_j) |∇p|`, i.e.
//! first order in h times η; the pair together remains exactly conservative. The floored pair acts
//! as one merged cell (for split squares: the square, centred at the common circumcentre), which is
//! the consistent limit. Measured on a 16×8 split-square grid with a linear solution
//! (`tests/flow_tpfa.rs`), the relative error of the total flux is 0.24 for η = 1 (i.e. falling
//! back to centroid distances on the face, no better than centroid TPFA's 0.12), 3.3e-3 for
//! η = 1e-2, 3.3e-4 for 1e-3 and 4.7e-7 for 1e-6: it is proportional to η. The default
//! `η` = [`DEFAULT_DISTANCE_FLOOR_FRACTION`] = 1e-6 makes the error negligible; the price is a
//! transmissibility up to ~1/η times the typical one on floored faces. That strong coupling is
//! benign for direct solvers and for AMG (it aggregates the pair), and no worse than the
//! fracture/matrix contrasts (1e8 and more) the solvers must handle anyway; raise η (options) if a
//! simple point smoother struggles. Floored interior faces are counted in
//! [`Tpfa::cocircular_faces`]. A sum `d_i + d_j < −tol` (the circumcentres in the wrong order) means
//! the pair violates the Delaunay empty-circle property: [`FlowError::NotDelaunay`].
//!
//! # Boundary faces (circumcentres)
//! A Dirichlet edge needs `α_i = A k_n / d_i` with `d_i > 0`; an angle of 90° or more facing a
//! boundary edge (the edge is not *Gabriel*) puts the circumcentre on or beyond the boundary. The
//! same floor is applied, `d_eff = max(d_i, η δ_i)`, so α stays positive and finite; the cell
//! pressure is then pinned close to the boundary value (a first-order local error). Such edges are
//! counted in [`Tpfa::non_gabriel_boundary_faces`]; the mesher removes them by splitting the edge
//! (Gabriel condition), and callers should warn when the count is non-zero and the edge carries a
//! Dirichlet condition.

use super::FlowError;
use crate::geometry::{
    centroid, circumcentre, dot, edge_outward_normal, length, midpoint, signed_area,
    signed_distance_to_line,
};
use crate::mesh::{CellId, Mesh, NodeId};

/// Default floor fraction η for circumcentre distances (see the module documentation).
pub const DEFAULT_DISTANCE_FLOOR_FRACTION: f64 = 1e-6;

/// Relative tolerance (times the edge length) below which a negative circumcentre distance sum is
/// taken as round-off of a cocircular pair rather than a non-Delaunay pair.
const DELAUNAY_TOLERANCE: f64 = 1e-9;

/// Where the cell pressure of a triangle lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CellCentre {
    /// Circumcentre: consistent TPFA on Delaunay meshes for isotropic permeability.
    #[default]
    Circumcentre,
    /// Centroid: the report's choice (Karimi-Fard et al. 2004); not consistent on general triangles.
    Centroid,
}

/// Options of [`build_tpfa_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TpfaOptions {
    /// Cell centre choice.
    pub centre: CellCentre,
    /// Floor η on circumcentre distances as a fraction of the centroid normal distance (0 < η ≤ 1).
    /// Unused for centroids.
    pub distance_floor_fraction: f64,
}

impl Default for TpfaOptions {
    fn default() -> Self {
        Self {
            centre: CellCentre::Circumcentre,
            distance_floor_fraction: DEFAULT_DISTANCE_FLOOR_FRACTION,
        }
    }
}

/// An interior face (mesh edge shared by two triangles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TpfaFace {
    /// The two cells, `cells[0] < cells[1]`; fluxes are positive from `cells[0]` to `cells[1]`.
    pub cells: [CellId; 2],
    /// Transmissibility T (m² per unit thickness), finite and > 0.
    pub transmissibility: f64,
    /// Edge nodes.
    pub nodes: [NodeId; 2],
    /// Edge length A (m).
    pub length: f64,
    /// Edge midpoint (m).
    pub midpoint: [f64; 2],
    /// Unit normal pointing from `cells[0]` to `cells[1]`.
    pub normal: [f64; 2],
    /// True when the circumcentre distance floor was active on this face (cocircular pair).
    pub floored: bool,
}

/// A boundary face (mesh edge with one triangle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TpfaBoundaryFace {
    /// The cell the edge belongs to.
    pub cell: CellId,
    /// Boundary part id (index into `Mesh::part_names`).
    pub part: u32,
    /// Half transmissibility α (m² per unit thickness), finite and > 0: the transmissibility of a
    /// Dirichlet condition applied at the edge midpoint.
    pub half_transmissibility: f64,
    /// Edge length (m), for prescribed fluxes.
    pub length: f64,
    /// Edge nodes as in `Mesh::boundary_edges` (domain on the left).
    pub nodes: [NodeId; 2],
    /// Edge midpoint (m): where a prescribed boundary pressure is evaluated.
    pub midpoint: [f64; 2],
    /// Outward unit normal.
    pub normal: [f64; 2],
    /// True when the distance floor was active (circumcentre on or beyond the edge: non-Gabriel).
    pub floored: bool,
}

/// TPFA connectivity of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Tpfa {
    /// Interior faces, sorted by `(cells[0], cells[1])`.
    pub faces: Vec<TpfaFace>,
    /// Boundary faces, in the order of `Mesh::boundary_edges`.
    pub boundary_faces: Vec<TpfaBoundaryFace>,
    /// Cell centres x_i (m) where cell pressures live (circumcentres or centroids).
    pub cell_centres: Vec<[f64; 2]>,
    /// Cell volumes |Ω_i| (m² = m³ per m of thickness).
    pub cell_volumes: Vec<f64>,
    /// The centre choice used.
    pub centre: CellCentre,
    /// Interior faces on which the circumcentre distance floor was active (cocircular pairs).
    pub cocircular_faces: usize,
    /// Boundary faces whose circumcentre lies on or beyond the edge (obtuse or right angle facing
    /// the boundary; the edge is not Gabriel). Their α uses the floored distance; warn when such a
    /// face carries a Dirichlet condition.
    pub non_gabriel_boundary_faces: usize,
}

impl Tpfa {
    /// Interior faces of each cell (indices into `faces`), in increasing order.
    pub fn cell_faces(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.cell_centres.len()];
        for (f, face) in self.faces.iter().enumerate() {
            out[face.cells[0] as usize].push(f);
            out[face.cells[1] as usize].push(f);
        }
        out
    }
}

/// Builds the TPFA connectivity with default options ([`TpfaOptions::default`] but with the given
/// centre choice). `permeability(cell)` returns the cell's permeability tensor (m²), symmetric
/// positive definite.
pub fn build_tpfa(
    mesh: &Mesh,
    permeability: &dyn Fn(CellId) -> [[f64; 2]; 2],
    centre: CellCentre,
) -> Result<Tpfa, FlowError> {
    build_tpfa_with(
        mesh,
        permeability,
        &TpfaOptions {
            centre,
            ..TpfaOptions::default()
        },
    )
}

fn check_permeability(cell: CellId, k: [[f64; 2]; 2]) -> Result<(), FlowError> {
    let err = |reason| FlowError::InvalidPermeability {
        cell,
        tensor: k,
        reason,
    };
    if k.iter().flatten().any(|v| !v.is_finite()) {
        return Err(err("entries must be finite"));
    }
    let scale = k[0][0].abs().max(k[1][1].abs());
    if (k[0][1] - k[1][0]).abs() > 1e-12 * scale {
        return Err(err("the tensor must be symmetric"));
    }
    let det = k[0][0] * k[1][1] - k[0][1] * k[1][0];
    if k[0][0] <= 0.0 || det <= 0.0 {
        return Err(err("the tensor must be positive definite"));
    }
    Ok(())
}

fn mat_vec(k: &[[f64; 2]; 2], n: [f64; 2]) -> [f64; 2] {
    [
        k[0][0] * n[0] + k[0][1] * n[1],
        k[1][0] * n[0] + k[1][1] * n[1],
    ]
}

/// Geometry of one side of a face as seen from one cell.
struct Side {
    cell: CellId,
    /// Normal permeability n·K n (m²), n out of this cell.
    k_normal: f64,
    /// Signed circumcentre distance (m − c)·n (m).
    d_circ: f64,
    /// Centroid normal distance (m − g)·n > 0 (m).
    d_centroid_normal: f64,
    /// Centroid-based half transmissibility A (K n·f)/D (m²).
    alpha_centroid: f64,
}

/// Builds the TPFA connectivity. See the module documentation for the formulas and for the
/// treatment of cocircular pairs and non-Gabriel boundary edges.
///
/// Errors: a clockwise or degenerate triangle, a non-SPD permeability, a non-manifold edge,
/// boundary edges that disagree with the topology, a non-Delaunay pair (circumcentres), a
/// non-positive centroid half transmissibility (strong anisotropy), or a bad option.
pub fn build_tpfa_with(
    mesh: &Mesh,
    permeability: &dyn Fn(CellId) -> [[f64; 2]; 2],
    options: &TpfaOptions,
) -> Result<Tpfa, FlowError> {
    let eta = options.distance_floor_fraction;
    if !(eta.is_finite() && eta > 0.0 && eta <= 1.0) {
        return Err(FlowError::InvalidParameter {
            name: "distance_floor_fraction",
            value: eta,
            reason: "must be in (0, 1]",
        });
    }
    let cells = CellData::of(mesh, permeability)?;
    let interior = interior_faces(mesh, &cells, options)?;
    let (boundary_faces, non_gabriel_boundary_faces) =
        boundary_faces(mesh, &cells, options, &interior.one_sided)?;
    let cell_centres = match options.centre {
        CellCentre::Circumcentre => cells.circ,
        CellCentre::Centroid => cells.cent,
    };
    Ok(Tpfa {
        faces: interior.faces,
        boundary_faces,
        cell_centres,
        cell_volumes: cells.volumes,
        centre: options.centre,
        cocircular_faces: interior.cocircular_faces,
        non_gabriel_boundary_faces,
    })
}

/// Per cell: volume, circumcentre, centroid and permeability tensor.
struct CellData {
    volumes: Vec<f64>,
    circ: Vec<[f64; 2]>,
    cent: Vec<[f64; 2]>,
    perms: Vec<[[f64; 2]; 2]>,
}

impl CellData {
    /// The cell data of `mesh`; errors on a node out of range, a clockwise or degenerate triangle
    /// or a bad permeability, cell by cell.
    fn of(
        mesh: &Mesh,
        permeability: &dyn Fn(CellId) -> [[f64; 2]; 2],
    ) -> Result<CellData, FlowError> {
        let num_cells = mesh.num_cells();
        let mut volumes = Vec::with_capacity(num_cells);
        let mut circ = Vec::with_capacity(num_cells);
        let mut cent = Vec::with_capacity(num_cells);
        let mut perms = Vec::with_capacity(num_cells);
        for c in 0..num_cells as CellId {
            let t = mesh.triangles[c as usize];
            if t.iter().any(|&n| n as usize >= mesh.num_nodes()) {
                return Err(FlowError::DegenerateCell {
                    cell: c,
                    area: f64::NAN,
                });
            }
            let x = mesh.cell_coords(c);
            let area = signed_area(x[0], x[1], x[2]);
            if !(area.is_finite() && area > 0.0) {
                return Err(FlowError::DegenerateCell { cell: c, area });
            }
            let k = permeability(c);
            check_permeability(c, k)?;
            volumes.push(area);
            circ.push(circumcentre(&x));
            cent.push(centroid(&x));
            perms.push(k);
        }
        Ok(CellData {
            volumes,
            circ,
            cent,
            perms,
        })
    }

    /// Local edge `e` of `cell` seen from that cell: its [`Side`], the edge midpoint, the unit
    /// normal out of the cell and the edge length. Errors (centroids) on a non-positive centroid
    /// half transmissibility.
    fn side(
        &self,
        mesh: &Mesh,
        centre: CellCentre,
        cell: CellId,
        e: usize,
    ) -> Result<(Side, [f64; 2], [f64; 2], f64), FlowError> {
        let x = mesh.cell_coords(cell);
        let (a, b) = (x[e], x[(e + 1) % 3]);
        let n = edge_outward_normal(a, b);
        let m = midpoint(a, b);
        let area_len = length(a, b);
        let k = &self.perms[cell as usize];
        let kn = mat_vec(k, n);
        let g = self.cent[cell as usize];
        let fvec = [m[0] - g[0], m[1] - g[1]];
        let big_d2 = dot(fvec, fvec);
        let alpha_centroid = area_len * dot(kn, fvec) / big_d2;
        let t = mesh.triangles[cell as usize];
        if centre == CellCentre::Centroid && (alpha_centroid.is_nan() || alpha_centroid <= 0.0) {
            return Err(FlowError::NonPositiveHalfTransmissibility {
                cell,
                nodes: [t[e], t[(e + 1) % 3]],
                value: alpha_centroid,
            });
        }
        Ok((
            Side {
                cell,
                k_normal: dot(kn, n),
                d_circ: signed_distance_to_line(self.circ[cell as usize], m, n),
                d_centroid_normal: signed_distance_to_line(g, m, n),
                alpha_centroid,
            },
            m,
            n,
            area_len,
        ))
    }
}

/// The interior faces of a mesh, and its edges with one cell.
struct Interior {
    /// Sorted by `(cells[0], cells[1])`.
    faces: Vec<TpfaFace>,
    /// Edges with one incident cell `(cell, local edge)`, sorted by edge.
    one_sided: Vec<([NodeId; 2], (CellId, usize))>,
    /// Faces on which the circumcentre distance floor was active.
    cocircular_faces: usize,
}

/// The interior faces with their transmissibilities, visiting the edges in order (deterministic
/// face order and error reports). Errors on an edge of more than two cells.
fn interior_faces(
    mesh: &Mesh,
    cells: &CellData,
    options: &TpfaOptions,
) -> Result<Interior, FlowError> {
    // Edge -> (cell, local edge) incidences, sorted by edge (then cell): each edge's incidences
    // are a contiguous run, visited in edge order (deterministic face order and error reports).
    // A sorted list rather than a hash map of vectors: 5x faster at a million cells.
    let incidences = mesh.edge_incidences();
    let mut faces = Vec::new();
    let mut one_sided: Vec<([NodeId; 2], (CellId, usize))> = Vec::new();
    let mut cocircular_faces = 0;
    let mut inc = Vec::with_capacity(2);
    for run in incidences.chunk_by(|a, b| a.0 == b.0) {
        let key = &run[0].0;
        inc.clear();
        inc.extend(run.iter().map(|&(_, c, e)| (c, e as usize)));
        match inc.as_slice() {
            [only] => {
                one_sided.push((*key, *only));
            }
            [p, q] => {
                let face = interior_face(mesh, cells, options, *key, *p, *q)?;
                if face.floored {
                    cocircular_faces += 1;
                }
                faces.push(face);
            }
            _ => {
                return Err(FlowError::NonManifoldEdge {
                    nodes: *key,
                    count: inc.len(),
                })
            }
        }
    }
    // Unique keys (one face per edge): the unstable sort is deterministic.
    faces.sort_unstable_by_key(|f| (f.cells[0], f.cells[1], f.nodes));
    Ok(Interior {
        faces,
        one_sided,
        cocircular_faces,
    })
}

/// The face of edge `key` between the cells of `p` and `q` (`(cell, local edge)`), oriented from
/// the smaller cell. Errors (circumcentres) on a non-Delaunay pair.
fn interior_face(
    mesh: &Mesh,
    cells: &CellData,
    options: &TpfaOptions,
    key: [NodeId; 2],
    p: (CellId, usize),
    q: (CellId, usize),
) -> Result<TpfaFace, FlowError> {
    let (p, q) = if p.0 < q.0 { (p, q) } else { (q, p) };
    let (si, m, n, a_len) = cells.side(mesh, options.centre, p.0, p.1)?;
    let (sj, _, _, _) = cells.side(mesh, options.centre, q.0, q.1)?;
    let (t, floored) = match options.centre {
        CellCentre::Centroid => (
            si.alpha_centroid * sj.alpha_centroid / (si.alpha_centroid + sj.alpha_centroid),
            false,
        ),
        CellCentre::Circumcentre => {
            let sum = si.d_circ + sj.d_circ;
            if sum < -DELAUNAY_TOLERANCE * a_len {
                return Err(FlowError::NotDelaunay {
                    cells: [si.cell, sj.cell],
                    nodes: key,
                    distance: sum,
                });
            }
            circumcentre_transmissibility(&si, &sj, a_len, options.distance_floor_fraction)
        }
    };
    Ok(TpfaFace {
        cells: [si.cell, sj.cell],
        transmissibility: t,
        nodes: key,
        length: a_len,
        midpoint: m,
        normal: n,
        floored,
    })
}

/// The boundary faces, in the order of `Mesh::boundary_edges`, and how many of them are
/// floored (non-Gabriel). Errors when the boundary edge records and the mesh's edges with one
/// cell (`one_sided`) disagree.
fn boundary_faces(
    mesh: &Mesh,
    cells: &CellData,
    options: &TpfaOptions,
    one_sided: &[([NodeId; 2], (CellId, usize))],
) -> Result<(Vec<TpfaBoundaryFace>, usize), FlowError> {
    let eta = options.distance_floor_fraction;
    let mut boundary_faces = Vec::with_capacity(mesh.boundary_edges.len());
    let mut non_gabriel_boundary_faces = 0;
    let mut seen = vec![false; one_sided.len()];
    for be in &mesh.boundary_edges {
        let [a, b] = be.nodes;
        let key = if a < b { [a, b] } else { [b, a] };
        let bad = FlowError::BadBoundaryEdge {
            nodes: be.nodes,
            cell: be.cell,
            part: be.part,
        };
        let Ok(at) = one_sided.binary_search_by_key(&key, |o| o.0) else {
            return Err(bad);
        };
        let (cell, e) = one_sided[at].1;
        if cell != be.cell || be.part as usize >= mesh.part_names.len() || seen[at] {
            return Err(bad);
        }
        seen[at] = true;
        let (s, m, n, a_len) = cells.side(mesh, options.centre, cell, e)?;
        let (alpha, floored) = match options.centre {
            CellCentre::Centroid => (s.alpha_centroid, false),
            CellCentre::Circumcentre => {
                let floor = eta * s.d_centroid_normal;
                let floored = s.d_circ < floor;
                (a_len * s.k_normal / s.d_circ.max(floor), floored)
            }
        };
        if floored {
            non_gabriel_boundary_faces += 1;
        }
        boundary_faces.push(TpfaBoundaryFace {
            cell,
            part: be.part,
            half_transmissibility: alpha,
            length: a_len,
            nodes: be.nodes,
            midpoint: m,
            normal: n,
            floored,
        });
    }
    // The first (smallest) boundary edge of the mesh that no boundary edge record names.
    if let Some((key, (cell, _))) = one_sided
        .iter()
        .zip(&seen)
        .find(|(_, &s)| !s)
        .map(|(o, _)| o)
    {
        return Err(FlowError::MissingBoundaryEdge {
            nodes: *key,
            cell: *cell,
        });
    }
    Ok((boundary_faces, non_gabriel_boundary_faces))
}

/// Circumcentre transmissibility of one interior face with the distance floor. Returns
/// `(T, floored)`.
///
/// When both signed distances are at least their floors, `T = A / (d_i/k_i + d_j/k_j)`: the
/// harmonic combination, exact for heterogeneous isotropic k. Otherwise (one centre on or beyond
/// the face, which is normal for an obtuse Delaunay triangle, or a cocircular pair) the split
/// between the two sides has no physical meaning and `T = A k̄ / max(d_i + d_j, η (δ_i + δ_j))`
/// with `k̄ = (δ_i + δ_j) / (δ_i/k_i + δ_j/k_j)`, the centroid-weighted harmonic mean of the normal
/// permeabilities (exactly k when homogeneous, so the face is still consistent when not floored).
fn circumcentre_transmissibility(si: &Side, sj: &Side, a_len: f64, eta: f64) -> (f64, bool) {
    let (di, dj) = (si.d_circ, sj.d_circ);
    let (gi, gj) = (si.d_centroid_normal, sj.d_centroid_normal);
    if di >= eta * gi && dj >= eta * gj {
        return (a_len / (di / si.k_normal + dj / sj.k_normal), false);
    }
    let k_bar = (gi + gj) / (gi / si.k_normal + gj / sj.k_normal);
    let floor = eta * (gi + gj);
    let sum = di + dj;
    (a_len * k_bar / sum.max(floor), sum < floor)
}
