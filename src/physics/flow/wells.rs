//! Wells in 2D: a well is a point (a vertical well crossing the unit-thickness slab) located in
//! one matrix cell.
//!
//! * Rate control: a point source `Q` (m³/s per m of thickness, injection > 0) in the well cell,
//!   see [`super::rate_well_flux`].
//! * Bottom-hole-pressure control: `q = WI λ (p_bh − p_cell)` (injection > 0) with the Peaceman
//!   well index `WI = 2π k / ln(r_e / r_w)` (m² per m of thickness) — [`bhp_well_flux`],
//!   [`peaceman_well_index`].
//!
//! # Equivalent radius r_e on triangles
//! Peaceman (1978, SPE J. 18(3):183–194) defines `r_e` as the radius at which the exact steady
//! radial pressure `p(r) = p_w − q/(2π k λ) ln(r/r_w)` equals the computed well-cell pressure, and
//! obtains it from the discrete flux balance of the well cell with the neighbours' pressures taken
//! from the exact radial solution. Applied to our own TPFA stencil (neighbours j at distance `r_j`
//! from the well, transmissibilities T_j), the balance
//! `q = λ Σ_j T_j (p(r_e) − p(r_j))` gives
//!
//! ```text
//! ln r_e = ( Σ_j T_j ln r_j − 2π k ) / Σ_j T_j .
//! ```
//!
//! On a square grid (four neighbours at Δx, T_j = k) this is `r_e = e^{−π/2} Δx ≈ 0.208 Δx`,
//! Peaceman's classical result (the familiar `0.14 √(Δx² + Δy²)` is its approximation for
//! rectangles). The same derivation underlies the well models for control-volume methods of
//! Chen & Zhang (2009, Int. J. Numer. Anal. Model. 6(3):375–388). We use it as is for any triangle
//! and either centre choice, because it is the index that matches the transmissibilities actually
//! used: for an equilateral mesh with circumcentres it gives `r_e ≈ 0.172 h` (h: side length).
//! Cocircular neighbours (faces with the distance floor active, see [`super::tpfa`]) are merged
//! into the well cell's stencil first: the merged pair is a rectangle whose centre is the common
//! circumcentre, so a split square grid recovers Peaceman's 0.208 Δx. Dirichlet edges of the
//! (merged) well cell count as neighbours at their midpoints with T = α; no-flow edges carry
//! nothing. The derivation assumes homogeneous isotropic k around the well (for anisotropic K pass
//! `√det K`, as Peaceman 1983 does).

use super::{positive, FlowError, Tpfa};
use crate::geometry::length;
use crate::mesh::{CellId, Mesh};

/// The cell containing `point`, or `None` when the point is outside the mesh.
///
/// Robust point-in-triangle test by barycentric coordinates with a relative tolerance of 1e-12:
/// a point on an edge or at a vertex belongs to several triangles; the one in which it lies
/// deepest (largest smallest barycentric coordinate) wins, ties going to the lowest cell index, so
/// the answer is deterministic and independent of the triangle order only up to exact ties.
/// Linear in the number of cells (wells are few).
pub fn locate_cell(mesh: &Mesh, point: [f64; 2]) -> Option<CellId> {
    if !(point[0].is_finite() && point[1].is_finite()) {
        return None;
    }
    let valid = |&c: &CellId| {
        let t = mesh.triangles[c as usize];
        t.iter().all(|&n| (n as usize) < mesh.num_nodes())
    };
    crate::mesh::locate::deepest_cell(mesh, (0..mesh.num_cells() as CellId).filter(valid), point)
}

/// Peaceman equivalent radius r_e (m) of a well at `well_point` in cell `cell` (see the module
/// documentation for the formula and its source).
///
/// * `permeability`: isotropic permeability k around the well (m²; `√det K` if anisotropic);
/// * `dirichlet_parts`: boundary part ids that carry a prescribed pressure (their edges of the
///   well cell act as neighbours).
///
/// Errors: unknown cell, non-positive k, a well cell without any transmissible connection.
pub fn peaceman_equivalent_radius(
    tpfa: &Tpfa,
    cell: CellId,
    well_point: [f64; 2],
    permeability: f64,
    dirichlet_parts: &[u32],
) -> Result<f64, FlowError> {
    positive("permeability", permeability)?;
    if cell as usize >= tpfa.cell_centres.len() {
        return Err(FlowError::InvalidParameter {
            name: "cell",
            value: cell as f64,
            reason: "no such cell",
        });
    }
    // Merge cocircular neighbours (floored faces) into the well cell's cluster.
    let mut cluster = vec![cell];
    let mut k = 0;
    while k < cluster.len() {
        let c = cluster[k];
        for f in tpfa
            .faces
            .iter()
            .filter(|f| f.floored && f.cells.contains(&c))
        {
            let other = if f.cells[0] == c {
                f.cells[1]
            } else {
                f.cells[0]
            };
            if !cluster.contains(&other) {
                cluster.push(other);
            }
        }
        k += 1;
    }
    let mut sum_t = 0.0;
    let mut sum_t_ln_r = 0.0;
    let mut add = |t: f64, x: [f64; 2], a_len: f64| {
        // A neighbour centre on the well point itself (only with an off-centre well next to a
        // degenerate stencil) is kept at a tiny positive distance.
        let r = length(x, well_point).max(1e-12 * a_len);
        sum_t += t;
        sum_t_ln_r += t * r.ln();
    };
    for f in &tpfa.faces {
        let in0 = cluster.contains(&f.cells[0]);
        let in1 = cluster.contains(&f.cells[1]);
        if in0 != in1 {
            let other = if in0 { f.cells[1] } else { f.cells[0] };
            add(
                f.transmissibility,
                tpfa.cell_centres[other as usize],
                f.length,
            );
        }
    }
    for b in &tpfa.boundary_faces {
        if cluster.contains(&b.cell) && dirichlet_parts.contains(&b.part) {
            add(b.half_transmissibility, b.midpoint, b.length);
        }
    }
    if sum_t.is_nan() || sum_t <= 0.0 {
        return Err(FlowError::IsolatedWellCell { cell });
    }
    Ok(((sum_t_ln_r - 2.0 * std::f64::consts::PI * permeability) / sum_t).exp())
}

/// Peaceman well index `WI = 2π k / ln(r_e / r_w)` (m² per m of thickness).
///
/// `permeability` k (m²), `equivalent_radius` r_e and `well_radius` r_w (m). Errors when
/// `r_e ≤ r_w` (the well is larger than the cell resolves: coarsen around the well).
pub fn peaceman_well_index(
    permeability: f64,
    equivalent_radius: f64,
    well_radius: f64,
) -> Result<f64, FlowError> {
    positive("permeability", permeability)?;
    positive("equivalent_radius", equivalent_radius)?;
    positive("well_radius", well_radius)?;
    if equivalent_radius <= well_radius {
        return Err(FlowError::WellRadiusTooLarge {
            equivalent_radius,
            well_radius,
        });
    }
    Ok(2.0 * std::f64::consts::PI * permeability / (equivalent_radius / well_radius).ln())
}

/// Outflow term of a bottom-hole-pressure-controlled well in its cell,
/// `WI λ (p_cell − p_bh)` (m²/s); the well's injection rate is its negative. Returns
/// `(outflow, ∂/∂p_cell)`.
pub fn bhp_well_flux(
    well_index: f64,
    mobility: f64,
    p_cell: f64,
    bottom_hole_pressure: f64,
) -> Result<(f64, f64), FlowError> {
    super::non_negative("well_index", well_index)?;
    super::non_negative("mobility", mobility)?;
    super::finite("p_cell", p_cell)?;
    super::finite("bottom_hole_pressure", bottom_hole_pressure)?;
    let c = well_index * mobility;
    Ok((c * (p_cell - bottom_hole_pressure), c))
}

/// Well index of a bottom-hole-pressure well in a fracture cell,
/// `WI = 2 k_f w L / (L/2 − r_w)²` (m² per m of thickness), so that the well's outflow is
/// `WI λ (p_f − p_bh)`.
///
/// Peaceman's radial index does not apply: in plane strain the well (a line through the thickness)
/// meets the fracture (a plane through the thickness) along a line, so the fracture flow towards
/// it is linear, through the two cross-sections of the aperture (area `w` per metre each), not
/// radial. The well is taken at the centre of the fracture cell of length L, fed equally from both
/// sides, and `p_f` as the mean of the linear profile `p_bh + (q/2) |s − r_w| / (λ k_f w)` over the
/// cell (the well bore, |s| < r_w, at `p_bh`); that mean gives the index above, `8 k_f w / L` for a
/// thin well. (With the cell-centre value instead, linear flow would give an infinite index.)
///
/// `permeability` k_f (m²), `aperture` w (m), `cell_length` L (m), `well_radius` r_w (m). Errors
/// when `r_w ≥ L/2` (the well is wider than the fracture cell resolves).
pub fn fracture_well_index(
    permeability: f64,
    aperture: f64,
    cell_length: f64,
    well_radius: f64,
) -> Result<f64, FlowError> {
    positive("permeability", permeability)?;
    positive("aperture", aperture)?;
    positive("cell_length", cell_length)?;
    positive("well_radius", well_radius)?;
    let half = 0.5 * cell_length;
    if well_radius >= half {
        return Err(FlowError::InvalidParameter {
            name: "well_radius",
            value: well_radius,
            reason: "must be smaller than half the length of the fracture cell the well sits in; reduce the well radius or make the fracture cells longer (coarser mesh) around the well",
        });
    }
    Ok(2.0 * permeability * aperture * cell_length / ((half - well_radius) * (half - well_radius)))
}
