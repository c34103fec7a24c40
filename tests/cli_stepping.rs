//! Adaptive time stepping (`time.adaptive`): steps grow after easy steps, are cut and retried on a
//! solver failure, output times are hit exactly, and a run that cannot go on stops cleanly with
//! every output it had written.

mod common;
use common::*;
use std::path::Path;

/// The Krylov solver that fails at long steps only on `tests/data/diffusion-square.toml`: Jacobi
/// preconditioned CG, at most 100 iterations. Measured: 53 iterations at dt = 5e-5 s, 78 at 1e-4 s,
/// 126 at 2e-4 s (h^2/c = 2.5e-3 s).
const WEAK_KRYLOV: [&str; 6] = [
    "-ksp_type",
    "cg",
    "-pc_type",
    "jacobi",
    "-ksp_max_it",
    "100",
];

fn diffusion() -> std::path::PathBuf {
    repo().join("tests/data/diffusion-square.toml")
}

/// The `timestep` values of a PVD file, and checks that every listed file exists.
fn pvd_times(dir: &Path, pvd: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join(pvd)).expect("pvd written");
    assert!(text.trim_end().ends_with("</VTKFile>"), "{text}");
    text.lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let attr = |name: &str| {
                let k = format!("{name}=\"");
                let s = l.find(&k).unwrap() + k.len();
                l[s..s + l[s..].find('"').unwrap()].to_string()
            };
            let file = attr("file");
            let p = vtu_array(&dir.join(&file), "pressure");
            assert!(p.iter().all(|v| v.is_finite()), "{file}");
            attr("timestep").parse::<f64>().unwrap()
        })
        .collect()
}

fn list(v: &serde_json::Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("summary has no {key}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn adaptive_steps_grow_on_terzaghi_and_hit_the_output_times() {
    let out = out_dir("adaptive_terzaghi");
    // The case's own schedule grows geometrically (first_step 0.005, growth 1.1, max_step 0.25):
    // the adaptive controller starts from the same first step and grows after easy steps.
    let s = run_ok(
        1,
        &repo().join("cases/terzaghi.toml"),
        &out,
        &["--set", "time.growth=1", "--set", "time.adaptive=true"],
    );
    let dts = list(&s, "dt_history");
    let steps = num(&s, &["steps"]) as usize - 1; // without the undrained step
    let end = 42.32666666666667;
    let fixed = (end / 0.005_f64).ceil() as usize;
    println!(
        "adaptive Terzaghi: {steps} steps (fixed at the first step: {fixed}), dt {:.3e} .. {:.3e}, cuts {}, pressure_l2_rel {:.3e}",
        dts[0],
        dts.iter().cloned().fold(0.0, f64::max),
        s["step_cuts"],
        num(&s, &["errors", "pressure_l2_rel"])
    );
    assert_eq!(s["status"], "ok");
    assert_eq!(dts.len(), steps);
    assert!(steps * 10 < fixed, "{steps} steps");
    assert_eq!(dts[0], 0.005);
    assert!(dts[1] > dts[0] && dts[2] > dts[1], "{dts:?}");
    // dt_max defaults to max_step.
    assert!(dts.iter().all(|&d| d <= 0.25 * (1.0 + 1e-12)), "{dts:?}");
    assert!(dts.iter().sum::<f64>() - end < 1e-9 * end);
    // Output times exactly, in the PVD and in the error history (t = 0: the undrained state).
    let outputs = [0.0, 0.8465333333333334, 8.465333333333334, end];
    assert_eq!(pvd_times(&out, "terzaghi.pvd"), outputs);
    let hist: Vec<f64> = s["error_history"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["time"].as_f64().unwrap())
        .collect();
    for t in outputs {
        assert!(hist.contains(&t), "{t} not in the error history");
    }
    // The accuracy of the case's own schedule (7.6e-3 at the end, README) is kept.
    assert!(num(&s, &["errors", "pressure_l2_rel"]) < 1e-2);
}

#[test]
fn adaptive_cuts_and_retries_a_krylov_failure() {
    let out = out_dir("adaptive_cut");
    let mut args = vec!["--set", "time.adaptive=true", "--set", "time.grow=2"];
    args.extend(WEAK_KRYLOV);
    let s = run_ok(1, &diffusion(), &out, &args);
    let dts = list(&s, "dt_history");
    let cuts = num(&s, &["step_cuts"]) as usize;
    let reasons: Vec<String> = s["solver"]["converged_reasons"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap().to_string())
        .collect();
    let failed = reasons.iter().filter(|r| r.contains("DIVERGED")).count();
    println!(
        "cut and retry: {} steps, {cuts} cuts, dt {:.2e} .. {:.2e}, mass balance {:.2e}",
        dts.len(),
        dts.iter().cloned().fold(f64::INFINITY, f64::min),
        dts.iter().cloned().fold(0.0, f64::max),
        num(&s, &["qoi", "mass_balance_max_rel"])
    );
    assert_eq!(s["status"], "ok");
    assert!(cuts > 0, "no step was cut");
    // Every failed attempt was a Krylov failure and was cut; every accepted step converged.
    assert_eq!(failed, cuts, "{reasons:?}");
    assert_eq!(reasons.len(), dts.len() + cuts);
    // The work of the failed attempts is counted apart: each ran into the 100-iteration limit.
    assert_eq!(num(&s, &["failed_krylov_iterations"]) as usize, 100 * cuts);
    // The controller grew past the failing step length and came back below it.
    assert!(dts.iter().all(|&d| d < 2e-4), "{dts:?}");
    assert!(dts.iter().any(|&d| d >= 5e-5), "{dts:?}");
    assert_eq!(pvd_times(&out, "diffusion-square.pvd"), [5e-4, 1e-3, 2e-3]);
}

#[test]
fn a_run_that_cannot_go_on_stops_and_keeps_its_outputs() {
    let out = out_dir("adaptive_give_up");
    // dt 5e-5 and 1e-4 converge, 2e-4 fails; the cut (x 0.1) would be below dt_min.
    let mut args = vec![
        "--set",
        "time.adaptive=true",
        "--set",
        "time.first_step=5e-5",
        "--set",
        "time.output_times=[]",
        "--set",
        "time.grow=2",
        "--set",
        "time.cut=0.1",
        "--set",
        "time.dt_min=5e-5",
    ];
    args.extend(WEAK_KRYLOV);
    let o = run(1, &diffusion(), &out, &args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    println!("{stderr}");
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let msg = stderr.lines().find(|l| l.starts_with("error:")).unwrap();
    for part in ["step 3", "t = 1.5", "dt_min", "KSP DIVERGED_ITS", "kept in"] {
        assert!(msg.contains(part), "`{part}` not in: {msg}");
    }
    let s = summary(&out);
    assert!(s["status"].as_str().unwrap().contains("dt_min"), "{s}");
    assert_eq!(list(&s, "dt_history"), [5e-5, 1e-4]);
    assert_eq!(num(&s, &["step_cuts"]), 1.0);
    assert_eq!(num(&s, &["dofs", "p"]), num(&s, &["mesh", "cells"]));
    // Both accepted steps were written, listed in a valid PVD; no temporary files are left.
    let times = pvd_times(&out, "diffusion-square.pvd");
    assert_eq!(times.len(), 2, "{times:?}");
    assert!(
        times[0] == 5e-5 && (times[1] - 1.5e-4).abs() < 1e-18,
        "{times:?}"
    );
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "diffusion-square.pvd",
            "diffusion-square_0000.vtu",
            "diffusion-square_0001.vtu",
            "summary.json"
        ]
    );
}

#[test]
fn adaptive_keys_are_checked() {
    let case = diffusion();
    let cases: [(&[&str], &str); 5] = [
        (&["time.grow=1.5"], "`time.grow`"),
        (&["time.adaptive=true", "time.grow=1"], "`time.grow`"),
        (&["time.adaptive=true", "time.cut=1.5"], "`time.cut`"),
        (&["time.adaptive=true", "time.dt_min=1e-3"], "`time.dt_min`"),
        (&["time.adaptive=true", "time.growth=1.2"], "`time.growth`"),
    ];
    for (sets, key) in cases {
        let mut args = Vec::new();
        for s in sets {
            args.push("--set");
            args.push(s);
        }
        let o = run(1, &case, &out_dir("adaptive_keys"), &args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{sets:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(key), "{sets:?}: {stderr}");
        assert!(stderr.contains("diffusion-square.toml"), "{stderr}");
    }
}

/// An output file that cannot be written (here a directory stands where the file goes) stops the
/// run with the file named, on 1 rank and on 2 ranks when only rank 1's piece fails (every rank
/// learns of it: no rank is left waiting); the outputs written before stay listed in the PVD.
#[test]
fn an_output_that_cannot_be_written_stops_every_rank() {
    let args = ["--set", "time.output_times=[]"];
    for ranks in [1, 2] {
        let out = out_dir(&format!("output_blocked_{ranks}"));
        let blocked = match ranks {
            1 => out.join("diffusion-square_0001.vtu"),
            _ => out.join("diffusion-square_0001/diffusion-square_0001_1.vtu"),
        };
        std::fs::create_dir_all(&blocked).unwrap();
        let o = run(ranks, &diffusion(), &out, &args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        println!("{ranks} rank(s):\n{stderr}");
        assert_eq!(o.status.code(), Some(1), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        let file = blocked.file_name().unwrap().to_string_lossy();
        assert!(
            stderr.contains("cannot write") && stderr.contains(&*file),
            "{stderr}"
        );
        if ranks == 2 {
            let part = "error: rank 1 could not write its part of diffusion-square_0001.pvtu: cannot write";
            assert!(stderr.contains(part), "{stderr}");
        }
        let times = pvd_times(&out, "diffusion-square.pvd");
        assert_eq!(times.len(), 1, "{times:?}");
    }
}

/// A run into a directory an earlier run with another number of ranks wrote to leaves nothing of
/// the other layout under its output names: after 2 ranks, 1 rank removes the `.pvtu` and the
/// pieces' directory; after that, 2 ranks remove the single `.vtu` and a piece of a third rank.
#[test]
fn a_run_into_a_used_directory_leaves_no_stale_output() {
    let args = ["--set", "time.output_times=[]"];
    let out = out_dir("output_reused");
    let stem = "diffusion-square_0001";
    let dir = out.join(stem);
    let o = run(2, &diffusion(), &out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join(format!("{stem}.pvtu")).is_file());
    assert!(dir.join(format!("{stem}_1.vtu")).is_file());
    let o = run(1, &diffusion(), &out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join(format!("{stem}.vtu")).is_file());
    assert!(!out.join(format!("{stem}.pvtu")).exists());
    assert!(!dir.exists(), "the pieces' directory is left");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(format!("{stem}_2.vtu")), "stale").unwrap();
    let o = run(2, &diffusion(), &out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join(format!("{stem}.vtu")).exists());
    assert!(!dir.join(format!("{stem}_2.vtu")).exists());
    for r in 0..2 {
        assert!(dir.join(format!("{stem}_{r}.vtu")).is_file());
    }
    // Every file the PVD lists exists and reads.
    assert!(!pvd_times(&out, "diffusion-square.pvd").is_empty());
}
