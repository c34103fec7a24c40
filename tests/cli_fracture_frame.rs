//! The fracture-frame "u" preconditioner (PC type `fpframe`, recipe
//! `petsc-options/poro-fieldsplit-frame.opts`, switched on by `-fp_fracture_frame_pc 1`) on the
//! coupled four-fractures scene (issue 6), and its input errors.

mod common;
use common::*;

/// Krylov iterations per step of the four-fractures scene, h = 0.3, t = 0, 100 s, 250 s.
fn four_fractures(ranks: usize, name: &str, extra: &[&str]) -> Vec<f64> {
    let case = repo().join("cases/four-fractures-conductive.toml");
    let mut args = FOUR_FRACTURES_SHORT.to_vec();
    // One linear solve per step: this scene's balance sits at its round-off level (5.6e-5),
    // above the refinement's 1e-8, which would add one correction solve to a step.
    args.extend(["-fp_mass_balance_tol", "0"]);
    args.extend_from_slice(extra);
    krylov_per_step(&run_ok(ranks, &case, &out_dir(name), &args))
}

/// On 1 and 2 ranks the frame preconditioner needs at most 22 FGMRES iterations per step (measured:
/// 20, 12, 14 on 1 rank, 20, 12, 15 on 2) and fewer than half of BoomerAMG's on "u" (47, 39, 46;
/// `-fp_fracture_sa 0`, the default before the fracture-aware aggregation, which it is compared to
/// in tests/cli_fracture_sa.rs).
#[test]
fn frame_preconditioner_cuts_the_iterations_on_1_and_2_ranks() {
    for ranks in [1, 2] {
        let base = four_fractures(
            ranks,
            &format!("frame_default_{ranks}"),
            &["-fp_fracture_sa", "0"],
        );
        let frame = four_fractures(
            ranks,
            &format!("frame_on_{ranks}"),
            &["-fp_fracture_frame_pc", "1"],
        );
        println!("{ranks} rank(s): Krylov per step default {base:?}, frame {frame:?}");
        assert_eq!(base.len(), 3, "t = 0 and two steps: {base:?}");
        assert_eq!(frame.len(), base.len(), "same steps: {frame:?}");
        for (f, b) in frame.iter().zip(&base) {
            assert!(*f <= 22.0, "{ranks} rank(s): {frame:?} above 22");
            assert!(2.0 * f < *b, "{ranks} rank(s): {frame:?} against {base:?}");
        }
    }
}

/// The embedded recipe and the file give the same solver (same iteration counts).
#[test]
fn frame_option_applies_the_recipe_file() {
    let a = four_fractures(1, "frame_opt", &["-fp_fracture_frame_pc", "1"]);
    let b = four_fractures(
        1,
        "frame_file",
        &["-options_file", "petsc-options/poro-fieldsplit-frame.opts"],
    );
    assert_eq!(a, b);
}

/// A bad `-fp_fracture_frame_pc` is a one-line input error naming the option and the value.
#[test]
fn bad_frame_option_is_an_input_error() {
    let case = repo().join("cases/four-fractures-conductive.toml");
    let o = run(
        1,
        &case,
        &out_dir("frame_bad"),
        &["--set", "mesh.size=0.6", "-fp_fracture_frame_pc", "maybe"],
    );
    assert_one_line_error(&o, 2, &["-fp_fracture_frame_pc", "maybe"]);
}

/// `fpframe` in a scene without fractures has no rotation: a one-line solver error that names the
/// PC type and the way out, not a crash.
#[test]
fn fpframe_without_fractures_is_a_clear_error() {
    let case = repo().join("cases/terzaghi.toml");
    let o = run(
        1,
        &case,
        &out_dir("frame_nofrac"),
        &["-fieldsplit_u_pc_type", "fpframe"],
    );
    assert_one_line_error(&o, 1, &["fpframe", "fractures"]);
}

/// The rotation (a matrix with the options prefix `fpframe_`, shown by `-fpframe_mat_view` when it
/// is assembled) is built only when an option chooses the PC type `fpframe`, directly or in a
/// composite's list; a fractured scene with the default recipe builds none.
#[test]
fn the_rotation_is_built_only_when_fpframe_is_chosen() {
    let case = repo().join("cases/four-fractures-conductive.toml");
    let mut base = FOUR_FRACTURES_TINY.to_vec();
    base.extend(["-fpframe_mat_view", "::ascii_info"]);
    for (name, extra, built) in [
        ("frame_view_default", &[][..], false),
        (
            "frame_view_recipe",
            &["-fp_fracture_frame_pc", "1"][..],
            true,
        ),
        (
            "frame_view_direct",
            &["-fieldsplit_u_pc_type", "fpframe"][..],
            true,
        ),
    ] {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let o = run(1, &case, &out_dir(name), &args);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(stdout.contains("(fpframe_)"), built, "{name}: {stdout}");
    }
}
