//! Residual kernels of backward-Euler single-phase flow, each with its derivatives.
//!
//! Every flux kernel returns the volumetric rate **out of** the cell (m²/s = m³/s per m of
//! thickness) so that the assembler adds `Δt × kernel` to the cell residual (see [`super`]). Short
//! math names are used inside kernels: `T` transmissibility (m²), `λ = 1/μ` mobility (1/(Pa·s)),
//! `ρ_f` fluid density (kg/m³), `g` gravity acceleration vector (m/s²), `x` cell centres (m).

use super::{finite, non_negative, FlowError};
use crate::geometry::dot;

/// Accumulation term of a matrix cell, `|Ω| [ (p − pⁿ)/M + b (εv − εvⁿ) ]` (m² = m³ per m).
///
/// * `volume` |Ω| (m²), `inv_biot_modulus` 1/M (1/Pa), `p`, `p_old` (Pa),
///   `biot_coefficient` b (-), `eps_v`, `eps_v_old` volumetric strain div u (-).
///
/// Returns `(residual, ∂/∂p, ∂/∂εv)`. Errors on a non-positive volume, a negative 1/M or
/// non-finite input.
pub fn accumulation(
    volume: f64,
    inv_biot_modulus: f64,
    p: f64,
    p_old: f64,
    biot_coefficient: f64,
    eps_v: f64,
    eps_v_old: f64,
) -> Result<(f64, f64, f64), FlowError> {
    let ([s, b], dp, de) = accumulation_parts(
        volume,
        inv_biot_modulus,
        p,
        p_old,
        biot_coefficient,
        eps_v,
        eps_v_old,
    )?;
    Ok((s + b, dp, de))
}

/// [`accumulation`] as its two physical terms, `[|Ω| (p − pⁿ)/M, |Ω| b (εv − εvⁿ)]` (storage and
/// Biot volume change), which the assembler adds separately: they cancel at an undrained step,
/// and the local mass balance measures each against the other.
pub fn accumulation_parts(
    volume: f64,
    inv_biot_modulus: f64,
    p: f64,
    p_old: f64,
    biot_coefficient: f64,
    eps_v: f64,
    eps_v_old: f64,
) -> Result<([f64; 2], f64, f64), FlowError> {
    super::positive("volume", volume)?;
    non_negative("inv_biot_modulus", inv_biot_modulus)?;
    non_negative("biot_coefficient", biot_coefficient)?;
    for (name, v) in [
        ("p", p),
        ("p_old", p_old),
        ("eps_v", eps_v),
        ("eps_v_old", eps_v_old),
    ] {
        finite(name, v)?;
    }
    let storage = volume * (p - p_old) * inv_biot_modulus;
    let biot = volume * biot_coefficient * (eps_v - eps_v_old);
    Ok((
        [storage, biot],
        volume * inv_biot_modulus,
        volume * biot_coefficient,
    ))
}

fn check_flux_inputs(t: f64, mobility: f64, rho_f: f64, g: [f64; 2]) -> Result<(), FlowError> {
    non_negative("transmissibility", t)?;
    non_negative("mobility", mobility)?;
    non_negative("fluid_density", rho_f)?;
    finite("gravity_x", g[0])?;
    finite("gravity_y", g[1])?;
    Ok(())
}

/// Two-point flux from cell i to cell j, `λ T (p_i − p_j − ρ_f g·(x_i − x_j))` (m²/s).
///
/// `g` is the gravity acceleration vector (e.g. `[0, -9.81]`), so hydrostatic `p = p₀ + ρ_f g·x`
/// gives zero flux. Returns `(flux, ∂/∂p_i, ∂/∂p_j)`; add `flux` to cell i's residual and subtract
/// it from cell j's (times Δt).
#[allow(clippy::too_many_arguments)]
pub fn face_flux(
    transmissibility: f64,
    mobility: f64,
    p_i: f64,
    p_j: f64,
    rho_f: f64,
    g: [f64; 2],
    x_i: [f64; 2],
    x_j: [f64; 2],
) -> Result<(f64, f64, f64), FlowError> {
    check_flux_inputs(transmissibility, mobility, rho_f, g)?;
    let lt = mobility * transmissibility;
    let dx = [x_i[0] - x_j[0], x_i[1] - x_j[1]];
    let flux = lt * (p_i - p_j - rho_f * dot(g, dx));
    Ok((flux, lt, -lt))
}

/// Flux out of a cell through a Dirichlet (prescribed pressure) boundary edge,
/// `λ α (p_cell − p_boundary − ρ_f g·(x_cell − x_face))` (m²/s), with `α` the face's half
/// transmissibility ([`super::TpfaBoundaryFace::half_transmissibility`]) and `x_face` the edge
/// midpoint where `p_boundary` applies. Returns `(outflow, ∂/∂p_cell)`.
#[allow(clippy::too_many_arguments)]
pub fn boundary_pressure_flux(
    half_transmissibility: f64,
    mobility: f64,
    p_cell: f64,
    p_boundary: f64,
    rho_f: f64,
    g: [f64; 2],
    x_cell: [f64; 2],
    x_face: [f64; 2],
) -> Result<(f64, f64), FlowError> {
    let (f, d, _) = face_flux(
        half_transmissibility,
        mobility,
        p_cell,
        p_boundary,
        rho_f,
        g,
        x_cell,
        x_face,
    )?;
    Ok((f, d))
}

/// Outflow through a boundary edge with a prescribed normal flux (m²/s).
///
/// `inflow_velocity` is the volumetric flux per unit area entering the domain (Darcy velocity
/// along the inward normal, m/s = m³/(m²·s); **positive = inflow**), `edge_length` in m. The
/// returned outflow is `−edge_length × inflow_velocity` (m²/s) and does not depend on pressure.
pub fn prescribed_boundary_flux(edge_length: f64, inflow_velocity: f64) -> Result<f64, FlowError> {
    non_negative("edge_length", edge_length)?;
    finite("inflow_velocity", inflow_velocity)?;
    Ok(-edge_length * inflow_velocity)
}

/// Outflow term of a rate-controlled well (point source) in its cell: `−Q` (m²/s), with `Q` the
/// volumetric rate per metre of thickness (m³/s per m = m²/s), **positive = injection**. Does not
/// depend on pressure.
pub fn rate_well_flux(injection_rate: f64) -> Result<f64, FlowError> {
    finite("injection_rate", injection_rate)?;
    Ok(-injection_rate)
}
