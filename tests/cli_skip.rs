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
    let dts: Vec<f64> = s["dt_history"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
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
