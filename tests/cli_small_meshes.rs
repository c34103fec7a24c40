//! No default recipe fails on the size of the mesh: every shipped case (cases/*.toml,
//! cases/stress/*.toml) runs with its built-in recipe at about a tenth of its cells (every mesh
//! size, `mesh.size` and each `mesh.refine.N.size`, times 3.2). Cases on a Gmsh `mesh.file`
//! (fracture-parallel-gmsh, gmsh-square, stress/slivers) cannot be coarsened and are left out;
//! where the fractures fix the mesh (stress/random-200-fractures, near-boundary-tip,
//! angle-5-degrees) the mesh coarsens less. A displacement field below `-fp_sa_max_coarse`
//! unknowns is solved directly, and `summary.solver.recipes.fpsa` says so.

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// The `--set` arguments that scale every mesh size of `case` by 3.2; `None` for a `mesh.file`.
fn coarser(case: &Path) -> Option<Vec<String>> {
    let text = std::fs::read_to_string(case).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    let mesh = doc.get("mesh")?.as_table()?;
    if mesh.contains_key("file") {
        return None;
    }
    let size = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
    let mut sets = Vec::new();
    if let Some(h) = mesh.get("size").and_then(size) {
        sets.push(format!("mesh.size={:e}", 3.2 * h));
    }
    let refine = mesh.get("refine").and_then(|r| r.as_array());
    for (i, r) in refine.into_iter().flatten().enumerate() {
        if let Some(h) = r.get("size").and_then(size) {
            sets.push(format!("mesh.refine.{i}.size={:e}", 3.2 * h));
        }
    }
    (!sets.is_empty()).then_some(sets)
}

fn shipped_cases() -> Vec<PathBuf> {
    let mut cases = Vec::new();
    for dir in ["cases", "cases/stress"] {
        for e in std::fs::read_dir(repo().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                cases.push(p);
            }
        }
    }
    cases.sort();
    cases
}

/// Runs `case` coarsened on `ranks` ranks; returns the summary.
fn run_coarse(case: &Path, sets: &[String], ranks: usize) -> serde_json::Value {
    let name = case.file_stem().unwrap().to_string_lossy().into_owned();
    let mut args = Vec::new();
    for s in sets {
        args.push("--set");
        args.push(s.as_str());
    }
    let s = run_ok(
        ranks,
        case,
        &out_dir(&format!("small_{name}_np{ranks}")),
        &args,
    );
    assert_eq!(s["status"], "ok", "{name}: {}", s["status"]);
    s
}

#[test]
fn every_shipped_case_runs_at_a_tenth_of_its_cells() {
    let cases: Vec<(PathBuf, Vec<String>)> = shipped_cases()
        .into_iter()
        .filter_map(|c| coarser(&c).map(|s| (c, s)))
        .collect();
    assert!(cases.len() >= 30, "{} cases", cases.len());
    // Two at a time (the machine has two cores).
    let next = std::sync::atomic::AtomicUsize::new(0);
    let direct = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some((case, sets)) = cases.get(i) else {
                    break;
                };
                let s = run_coarse(case, sets, 1);
                if let Some(note) = s["solver"]["recipes"]["fpsa"].as_str() {
                    let name = case.file_stem().unwrap().to_string_lossy().into_owned();
                    assert!(note.contains("direct"), "{name}: {note}");
                    direct.lock().unwrap().push(name);
                }
            });
        }
    });
    let mut direct = direct.into_inner().unwrap();
    direct.sort();
    println!("solved directly instead of fpsa: {direct:?}");
    // These two have split-node fractures and mechanics with fewer than 400 displacement
    // unknowns at this size (fpsa refused them before).
    for name in ["contact-compressed", "kn-injection"] {
        assert!(direct.iter().any(|d| d == name), "{name} not in {direct:?}");
    }
}

/// The direct solve of a too small displacement field on 2 ranks, in a coupled scene, and with the
/// mechanics-direct options file that the error advised before.
#[test]
fn a_small_coupled_fractured_scene_on_two_ranks() {
    let case = repo().join("cases/stress/kn-injection.toml");
    let sets = coarser(&case).unwrap();
    let s = run_coarse(&case, &sets, 2);
    assert!(s["solver"]["recipes"]["fpsa"].is_string());
    let mut args: Vec<&str> = Vec::new();
    for x in &sets {
        args.extend(["--set", x.as_str()]);
    }
    args.extend(["-options_file", "petsc-options/mechanics-direct.opts"]);
    let s = run_ok(2, &case, &out_dir("small_kn_direct_opts"), &args);
    assert_eq!(s["status"], "ok");
}
