//! Solver recipes on the coupled scene with split-node fractures (issue 6): the two-V-cycle recipe
//! on "u" and the fixed-stress multiplier option.

mod common;
use common::*;

/// Krylov iterations per step of the four-fractures scene, h = 0.3, three steps, with `extra`.
fn four_fractures(name: &str, extra: &[&str]) -> Vec<f64> {
    let case = repo().join("cases/four-fractures-conductive.toml");
    let mut args = FOUR_FRACTURES_SHORT.to_vec();
    args.extend_from_slice(extra);
    krylov_per_step(&run_ok(1, &case, &out_dir(name), &args))
}

/// Two BoomerAMG V-cycles per application on "u" need fewer FGMRES iterations than one on every
/// step after the undrained one (one V-cycle is the weak part with BoomerAMG on this scene, whose
/// default is now the fracture-aware aggregation; see docs/performance.md).
#[test]
fn two_v_cycles_on_u_cut_the_iterations_of_the_four_fractures_scene() {
    let k1 = four_fractures("ff_default", &["-fp_fracture_sa", "0"]);
    let k2 = four_fractures(
        "ff_2v",
        &["-options_file", "petsc-options/poro-fieldsplit-2v.opts"],
    );
    println!("Krylov per step: one V-cycle {k1:?}, two {k2:?}");
    assert_eq!(k1.len(), k2.len(), "same steps");
    assert!(k1.len() >= 3, "t = 0 and two steps: {k1:?}");
    for (a, b) in k1.iter().zip(&k2).skip(1) {
        assert!(
            b < a,
            "two V-cycles should need fewer iterations: {k1:?} against {k2:?}"
        );
    }
}

/// A bad `-fp_fixed_stress_scale` is a one-line input error naming the option.
#[test]
fn bad_fixed_stress_scale_is_an_input_error() {
    let case = repo().join("cases/terzaghi.toml");
    for bad in ["abc", "-1"] {
        let out = out_dir(&format!("fs_bad_{bad}"));
        let o = run(1, &case, &out, &["-fp_fixed_stress_scale", bad]);
        assert_one_line_error(&o, 2, &["-fp_fixed_stress_scale", bad]);
    }
}

/// The multiplier reaches the preconditioner: 4 b^2/K_dr changes the iteration counts.
#[test]
fn fixed_stress_scale_changes_the_preconditioner() {
    let k1 = four_fractures("fs_1", &[]);
    let k4 = four_fractures("fs_4", &["-fp_fixed_stress_scale", "4"]);
    println!("Krylov per step: scale 1 {k1:?}, scale 4 {k4:?}");
    assert_ne!(k1, k4);
}
