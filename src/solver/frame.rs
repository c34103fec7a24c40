//! The fracture-frame preconditioner of the displacement block (PC type `fpframe`, see
//! `src/petsc/c/frame_pc.c`): BoomerAMG on `R^T A_uu R`, where `R` rotates the two displacement
//! unknowns of every fracture node copy into the frame (t, n) of its fracture. A stiff normal
//! spring with free sliding, `kn (n . (u_a - u_b))^2`, then couples `un_a` with `un_b` (the same
//! unknown), which unknown-based systems AMG keeps; in x/y it couples `ux` and `uy` of both copies
//! with entries as large as the diagonal on inclined fractures, and AMG drops them.
//!
//! Measured (docs/performance.md): alone it needs more FGMRES iterations than plain BoomerAMG on
//! `A_uu` (the rotated copies' unknowns no longer match the x/y labels of their neighbours, which
//! unknown-based AMG interpolates from), so it is used in a symmetric multiplicative composite with
//! plain BoomerAMG (recipe `poro-fieldsplit-frame.opts`). That needs fewer iterations than the
//! default but no fewer than three plain V-cycles at 103k triangles, and more wall time, so it is
//! off by default: `-fp_fracture_frame_pc 1` applies the recipe.
//! The rotation is built in scenes with split-node fractures whenever an option names the PC type
//! (`Options::names_pc_type("fpframe")`, any prefix), so `-fieldsplit_u_pc_type fpframe` (or
//! `-pc_type fpframe` in mechanics-only scenes) works directly; the inner PC then reads the options
//! prefix `<prefix>rot_`. Scenes that do not use it build nothing.

use crate::dof::DofMap;
use crate::partition::Partition;
use crate::petsc::{self, Int, Mat, Options};
use crate::system::FractureMechanics;
use mpi::topology::SimpleCommunicator;

const KEY: &str = "-fp_fracture_frame_pc";

/// The recipe `-fp_fracture_frame_pc 1` applies (as defaults, before the scene's own recipe).
pub const RECIPE: &str = include_str!("../../petsc-options/poro-fieldsplit-frame.opts");

/// Reads `-fp_fracture_frame_pc` (default 0) and, when it is 1 and the scene is coupled with
/// split-node fractures (`coupled_fractured`), applies [`RECIPE`] as defaults. Call before the
/// scene's recipe is applied (whose `-fieldsplit_u_pc_type` is a default too). Returns the band
/// of the rotation (`-fp_fracture_frame_band K`, default 0: the number of mesh edges over which
/// it decays away from the fracture copies; for [`install`]); errors are bad option values.
pub fn configure(coupled_fractured: bool) -> Result<usize, String> {
    let band = super::option_usize("-fp_fracture_frame_band", 0, 0)?;
    let hint = format!(
        "{KEY} 1 (the fracture-frame \"u\" preconditioner, recipe poro-fieldsplit-frame.opts) or {KEY} 0 (the default recipe)"
    );
    let on = super::option_switch(KEY, false, &hint)?;
    if coupled_fractured && on {
        Options::apply_defaults_text(RECIPE).map_err(|e| e.to_string())?;
    }
    Ok(band)
}

/// The canonical frame angle of a fracture with unit normal `n`: the angle in (-45, 45] degrees
/// (radians here) of the frame axes, which are the lines along `n` and the tangent. Any of the
/// four frames rotated by multiples of 90 degrees makes the normal spring a same-unknown coupling;
/// the canonical one is the closest to x/y, so that the rotated unknowns keep their x/y labels and
/// signs as far as possible (unknown-based AMG interpolates each label from its own kind).
pub fn frame_angle(n: [f64; 2]) -> f64 {
    use std::f64::consts::FRAC_PI_4;
    let phi = n[1].atan2(n[0]);
    let q = 2.0 * FRAC_PI_4;
    FRAC_PI_4 - (FRAC_PI_4 - phi).rem_euclid(q)
}

/// The rotation angle of each node copy of the split `mesh`: the fracture's canonical angle on the
/// copies of fracture faces (a copy on faces of several fractures, at a junction, takes its first
/// face's), decaying linearly to 0 over `band` edges of the mesh graph away from the fracture
/// (`band = 0`: only the copies are rotated). Copies with a prescribed displacement component
/// (`dirichlet[2 v + c]`) stay at 0, so that their unit rows stay unit rows.
pub fn copy_angles(
    mesh: &crate::mesh::Mesh,
    fm: &FractureMechanics,
    dirichlet: Option<&[Option<f64>]>,
    band: usize,
) -> Vec<f64> {
    let n = mesh.num_nodes();
    let mut source = vec![f64::NAN; n];
    let mut hops = vec![usize::MAX; n];
    for (face, g) in fm.faces.iter().zip(&fm.geometry) {
        for &v in face.iter().flatten() {
            let v = v as usize;
            if hops[v] == usize::MAX {
                hops[v] = 0;
                source[v] = frame_angle(g.normal);
            }
        }
    }
    // Breadth-first levels through the triangles (the copies of a split node are not adjacent),
    // one sweep per level: a node takes the angle of the first level-(l-1) node it meets.
    for level in 1..band {
        for t in &mesh.triangles {
            let Some(&from) = t.iter().find(|&&v| hops[v as usize] == level - 1) else {
                continue;
            };
            for &v in t {
                if hops[v as usize] == usize::MAX {
                    hops[v as usize] = level;
                    source[v as usize] = source[from as usize];
                }
            }
        }
    }
    let scale = |h: usize| 1.0 - h as f64 / band.max(1) as f64;
    let mut angle: Vec<f64> = (0..n)
        .map(|v| {
            if hops[v] == usize::MAX {
                0.0
            } else {
                source[v] * scale(hops[v])
            }
        })
        .collect();
    if let Some(d) = dirichlet {
        for (v, a) in angle.iter_mut().enumerate() {
            if d[2 * v].is_some() || d[2 * v + 1].is_some() {
                *a = 0.0;
            }
        }
    }
    angle
}

/// The 2x2 block of `R` (row-major, x/y rows, rotated-unknown columns) for angle `a`: the
/// rotation by `a`, so `R` is orthogonal and `u_xy = R u_rot`.
pub fn rotation_block(a: f64) -> [f64; 4] {
    let (s, c) = a.sin_cos();
    [c, -s, s, c]
}

/// Builds `R` in the numbering of the "u" split (each rank's owned u DOFs, contiguous, in rank
/// order) and hands it to the `fpframe` PC type. Returns the number of rotated copies (global).
pub fn install(
    world: &SimpleCommunicator,
    mesh: &crate::mesh::Mesh,
    fm: &FractureMechanics,
    dofs: &DofMap,
    part: &Partition,
    band: usize,
    dirichlet: Option<&[Option<f64>]>,
) -> Result<usize, String> {
    use mpi::collective::{CommunicatorCollectives, SystemOperation};
    use mpi::topology::Communicator;
    let rank = world.rank() as usize;
    let pe = |e: petsc::PetscError| e.to_string();
    let (u_first, u_count) = dofs.u_range(rank);
    let offset: usize = (0..rank).map(|r| dofs.u_range(r).1).sum();
    let nblocks = u_count / 2;
    let nnz = |_: &str| (vec![1 as Int; nblocks], vec![0 as Int; nblocks]);
    let mut r = Mat::new_square(world, "fpframe_", u_count, 2, nnz).map_err(pe)?;
    let mut blocks = vec![[1.0, 0.0, 0.0, 1.0]; nblocks];
    let angles = copy_angles(mesh, fm, dirichlet, band);
    let mut rotated = 0u64;
    for v in part.owned_nodes(rank) {
        let a = angles[v as usize];
        if a == 0.0 {
            continue;
        }
        let (gx, gy) = (dofs.u(v, 0), dofs.u(v, 1));
        // Only a node whose own two unknowns form an owned pair (not plate DOFs).
        if gx < 0 || gy != gx + 1 || (gx as usize) < u_first || gx as usize >= u_first + u_count {
            continue;
        }
        let local = gx as usize - u_first;
        if local % 2 != 0 {
            continue;
        }
        blocks[local / 2] = rotation_block(a);
        rotated += 1;
    }
    for (b, vals) in blocks.iter().enumerate() {
        let row = (offset + 2 * b) as Int;
        let idx = [row, row + 1];
        r.add_values(&idx, &idx, vals).map_err(pe)?;
    }
    r.assemble().map_err(pe)?;
    petsc::set_frame_rotation(&r).map_err(pe)?;
    let mut total = 0u64;
    world.all_reduce_into(&rotated, &mut total, SystemOperation::sum());
    Ok(total as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rotated frame of `frame_angle(n)`: one of its axes is +-n.
    fn axes(n: [f64; 2]) -> [[f64; 2]; 2] {
        let r = rotation_block(frame_angle(n));
        [[r[0], r[2]], [r[1], r[3]]]
    }

    #[test]
    fn frame_angle_is_canonical_and_aligns_an_axis_with_the_normal() {
        use std::f64::consts::FRAC_PI_4;
        let s = 0.5f64.sqrt();
        for n in [
            [s, -s],
            [-s, s],
            [s, s],
            [0.0, 1.0],
            [-1.0, 0.0],
            [0.6, 0.8],
            [-0.8, 0.6],
        ] {
            let a = frame_angle(n);
            assert!(
                a > -FRAC_PI_4 - 1e-12 && a <= FRAC_PI_4 + 1e-12,
                "{n:?}: {a}"
            );
            let [e0, e1] = axes(n);
            let d0 = (e0[0] * n[0] + e0[1] * n[1]).abs();
            let d1 = (e1[0] * n[0] + e1[1] * n[1]).abs();
            assert!((d0.max(d1) - 1.0).abs() < 1e-12, "{n:?}");
        }
        // Horizontal and vertical fractures keep x/y; both 45-degree diagonals get the same frame.
        assert!(frame_angle([0.0, 1.0]).abs() < 1e-15);
        assert!(frame_angle([-1.0, 0.0]).abs() < 1e-15);
        assert!((frame_angle([s, -s]) - frame_angle([s, s])).abs() < 1e-12);
    }

    #[test]
    fn spring_in_rotated_unknowns_couples_only_normal_unknowns() {
        // kn n n^T on the jump u_a - u_b, as 4x4 over (ax, ay, bx, by), rotated by blockdiag(R, R).
        let kn = 1.0e9;
        for n in [[0.5f64.sqrt(), -(0.5f64.sqrt())], [0.6, 0.8]] {
            let mut k = [[0.0; 4]; 4];
            for (i, si) in [1.0, -1.0].iter().enumerate() {
                for (j, sj) in [1.0, -1.0].iter().enumerate() {
                    for a in 0..2 {
                        for b in 0..2 {
                            k[2 * i + a][2 * j + b] = si * sj * kn * n[a] * n[b];
                        }
                    }
                }
            }
            let r = rotation_block(frame_angle(n));
            let rot = |x: usize, y: usize| -> f64 {
                let mut s = 0.0;
                for p in 0..4 {
                    for q in 0..4 {
                        let rp = if p / 2 == x / 2 {
                            r[2 * (p % 2) + x % 2]
                        } else {
                            0.0
                        };
                        let rq = if q / 2 == y / 2 {
                            r[2 * (q % 2) + y % 2]
                        } else {
                            0.0
                        };
                        s += rp * k[p][q] * rq;
                    }
                }
                s
            };
            // In x/y the cross-component entry ax-by is of the size of the diagonal.
            assert!(k[0][3].abs() > 0.4 * k[0][0]);
            // Rotated: only the unknown along the normal couples, with +-kn.
            let normal = if (r[0] * n[0] + r[2] * n[1]).abs() > 0.5 {
                0
            } else {
                1
            };
            for x in 0..4 {
                for y in 0..4 {
                    let expect = if x % 2 == normal && y % 2 == normal {
                        if x == y {
                            kn
                        } else {
                            -kn
                        }
                    } else {
                        0.0
                    };
                    assert!((rot(x, y) - expect).abs() < 1e-6 * kn, "{n:?} ({x},{y})");
                }
            }
        }
    }
}
