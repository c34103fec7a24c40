//! "Skip what a scene does not need", proven by `-log_view` event counts and by the files written.
//! Covered elsewhere, not repeated here: the DOF fields of mechanics-only, flow-only and coupled
//! scenes without fractures (no `pf`: `cli_poro::a_scene_has_only_the_fields_it_names`), fracture
//! DOFs when there are fractures (`cli_fracture`), and the reuse of the coupled Jacobian and
//! preconditioner over fixed steps (`cli_poro`, FpJacobian / PCSetUp counts).

mod common;
use common::*;

const SPLIT_EVENTS: [&str; 3] = ["MatCreateSubMats", "KSPSolve_FS_0", "KSPSolve_FS_Schu"];

fn log_view(case: &str, name: &str, sets: &[&str]) -> String {
    let mut args = Vec::new();
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    args.push("-log_view");
    let o = run(1, &repo().join(case), &out_dir(name), &args);
    assert!(
        o.status.success(),
        "{case}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn only_coupled_scenes_build_field_splits() {
    let mech = log_view("cases/elastic-patch.toml", "skip_mech", &[]);
    let flow = log_view("cases/flow-wells.toml", "skip_flow", &["time.steps=2"]);
    let coupled = log_view(
        "cases/terzaghi.toml",
        "skip_coupled",
        &["mesh.size=0.05", "time.end=1.0", "time.output_times=[]"],
    );
    let (m, f, c) = (
        log_view_counts(&mech, &SPLIT_EVENTS),
        log_view_counts(&flow, &SPLIT_EVENTS),
        log_view_counts(&coupled, &SPLIT_EVENTS),
    );
    println!("sub-matrix extractions, split solves (u, Schur): mechanics {m:?}, flow {f:?}, coupled {c:?}");
    assert_eq!(m, [0, 0, 0]);
    assert_eq!(f, [0, 0, 0]);
    assert!(c.iter().all(|&n| n > 0), "{c:?}");
    // One linear solve per step and nothing nested in single-field scenes.
    assert_eq!(log_view_counts(&mech, &["KSPSolve"]), [1]);
    assert_eq!(log_view_counts(&flow, &["KSPSolve"]), [2]);
}

#[test]
fn a_linear_flow_scene_assembles_and_sets_up_once() {
    let mut counts = Vec::new();
    for steps in [2, 8] {
        let text = log_view(
            "cases/flow-wells.toml",
            &format!("skip_reuse_{steps}"),
            &[&format!("time.steps={steps}")],
        );
        counts.push(log_view_counts(
            &text,
            &["FpJacobian", "PCSetUp", "KSPSolve"],
        ));
    }
    println!("flow-wells, 2 and 8 steps: FpJacobian, PCSetUp, KSPSolve = {counts:?}");
    assert_eq!(counts[0][..2], [1, 1]);
    assert_eq!(counts[1][..2], [1, 1]);
    assert_eq!(counts[1][2], 8);
}

#[test]
fn adaptive_steps_reassemble_only_when_the_step_changes() {
    let out = out_dir("skip_adaptive");
    let o = run(
        1,
        &repo().join("tests/data/diffusion-square.toml"),
        &out,
        &[
            "--set",
            "time.adaptive=true",
            "--set",
            "time.dt_max=1e-4",
            "-log_view",
        ],
    );
    assert!(o.status.success());
    let s = summary(&out);
    let dts = numbers(&s, "dt_history");
    // Changes of the step length along the run (the first step counts as one).
    let changes = 1 + dts.windows(2).filter(|w| w[0] != w[1]).count();
    let c = log_view_counts(&String::from_utf8_lossy(&o.stdout), &["FpJacobian"]);
    println!(
        "adaptive diffusion: {} steps, {changes} step-length changes, FpJacobian {}",
        dts.len(),
        c[0]
    );
    assert!(dts.len() > changes, "the step must settle at dt_max");
    assert_eq!(c[0], changes);
    assert_eq!(num(&s, &["jacobian_assemblies"]) as usize, changes);
}

fn files(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn outputs_only_when_asked() {
    let case = repo().join("cases/flow-wells.toml");
    let out = out_dir("skip_no_vtu");
    run_ok(1, &case, &out, &["--set", "output.vtu=false"]);
    assert_eq!(files(&out), ["summary.json"]);
    // The default: VTU and PVD per output time, no line CSV or PNG without [[output.line]].
    let out = out_dir("skip_default_outputs");
    run_ok(1, &case, &out, &["--set", "time.steps=2"]);
    assert_eq!(
        files(&out),
        [
            "flow-wells.pvd",
            "flow-wells_0000.vtu",
            "flow-wells_0001.vtu",
            "summary.json"
        ]
    );
}

/// Every `.vtu` and `.csv` file below `dir` (recursively), as (path relative to `dir`, bytes).
fn result_files(dir: &std::path::Path) -> Vec<(std::path::PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else if matches!(p.extension().and_then(|x| x.to_str()), Some("vtu" | "csv")) {
                let bytes = std::fs::read(&p).unwrap();
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), bytes));
            }
        }
    }
    out.sort();
    out
}

/// A coupled scene without contact re-assembles at each new step length (linear) or Newton
/// iteration (cubic law), but sets up the preconditioner of the displacements once: its matrix,
/// the u-u block, depends neither on the step nor on the state
/// (`system::tests::displacement_rows_do_not_depend_on_the_step`,
/// `fracture::mechanics::tests::displacement_block_depends_on_the_state_only_through_contact`).
/// Proven by the Galerkin products of the fracture-aware aggregation (`MatPtAPNumeric`, one per
/// coarse level and set-up), fewer `PCSetUp`, and the same iterations and results, byte for byte,
/// as with the preconditioner set up again with every Jacobian
/// (`-fieldsplit_u_ksp_reuse_preconditioner 0`), on 1 and 2 ranks.
#[test]
fn a_coupled_scene_without_contact_sets_up_its_displacement_preconditioner_once() {
    let events = ["FpJacobian", "MatPtAPNumeric", "PCSetUp"];
    let sets = ["time.end=1000", "time.output_times=[1000.0]"];
    // Linear, five step lengths after the undrained step; cubic law, Newton iterations per step.
    for name in ["four-fractures-conductive", "cubic-law-injection"] {
        for ranks in [1, 2] {
            let run_case = |label: &str, options: &[&str]| {
                let out = out_dir(&format!("skip_keep_u_{name}_{ranks}_{label}"));
                let case = format!("cases/{name}.toml");
                let (s, c) = run_with_events(ranks, &case, &out, &sets, options, &events);
                (s, c, result_files(&out))
            };
            let (s_keep, keep, files_keep) = run_case("kept", &[]);
            let (s_again, again, files_again) =
                run_case("again", &["-fieldsplit_u_ksp_reuse_preconditioner", "0"]);
            let assemblies = num(&s_keep, &["jacobian_assemblies"]) as usize;
            let dts = numbers(&s_keep, "dt_history");
            println!(
                "{name}, {ranks} rank(s), steps {dts:?} after the undrained one, {assemblies} assemblies: FpJacobian, MatPtAPNumeric, PCSetUp kept {keep:?}, set up again {again:?}"
            );
            assert!(assemblies >= 3, "several Jacobians");
            assert_eq!(keep[0], assemblies);
            assert_eq!(again[0], assemblies);
            assert!(keep[1] > 0, "fracture-aware aggregation on u");
            assert_eq!(
                keep[1] * assemblies,
                again[1],
                "one set-up of u against one per Jacobian"
            );
            assert!(keep[2] < again[2]);
            assert_eq!(krylov_per_step(&s_keep), krylov_per_step(&s_again));
            assert!(!files_keep.is_empty());
            assert!(
                files_keep == files_again,
                "{name}: results differ with the u preconditioner kept"
            );
        }
    }
}

/// With contact the u-u block follows the state, so the displacement preconditioner is set up
/// with every Jacobian: the default above is not applied (nor listed among the options).
#[test]
fn a_scene_with_contact_sets_up_its_displacement_preconditioner_every_time() {
    let out = out_dir("skip_keep_u_contact");
    let o = run(
        1,
        &repo().join("cases/stress/contact-compressed.toml"),
        &out,
        &["-log_view"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    let c = log_view_counts(&text, &["FpJacobian", "MatPtAPNumeric", "FpFlowRows"]);
    println!("contact-compressed: FpJacobian, MatPtAPNumeric, FpFlowRows = {c:?}");
    assert!(c[0] > 1, "Newton iterations");
    assert_eq!(c[2], 0, "every row of every Jacobian: contact changes them");
    assert!(
        c[1] >= c[0] && c[1] % c[0] == 0,
        "a set-up per Jacobian: {c:?}"
    );
    assert!(!text.contains("-fieldsplit_u_ksp_reuse_preconditioner"));
}
