//! The memory check before meshing: a mesh far too large for the machine is refused at once with
//! exit code 2 and a one-line message (estimate, available memory, `mesh.size`, the fix);
//! `--force` skips the check; the estimator agrees with measured peak memory within a factor 2.

mod common;
use common::*;
use fracporo::resources::{self, PhysicsKind};
use std::process::Output;
use std::time::{Duration, Instant};

/// Runs `fracporo run ARGS... -skip_petscrc` on `ranks` ranks with a 120 s limit.
fn run_args(ranks: usize, args: &[&str]) -> Output {
    run_limited(ranks, args, 120, &[])
}

fn error_lines(o: &Output) -> Vec<String> {
    String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.starts_with("error:") || l.starts_with("warning:"))
        .map(str::to_string)
        .collect()
}

/// 1e-4 m on the unit square: about 3.6e8 cells, hundreds of GB.
const HUGE: &str = "mesh.size=1e-4";

#[test]
fn a_mesh_too_large_for_the_memory_is_refused_before_meshing() {
    for ranks in [1, 2] {
        let dir = out_dir(&format!("memory_refused_{ranks}"));
        let t = Instant::now();
        let o = run_args(
            ranks,
            &[
                "cases/elastic-mms.toml",
                "--out",
                dir.to_str().unwrap(),
                "--set",
                HUGE,
            ],
        );
        let lines = error_lines(&o);
        assert_eq!(o.status.code(), Some(2), "{lines:?}");
        assert_eq!(lines.len(), 1, "{lines:?}");
        for needle in [
            "mesh.size = 0.0001",
            "GB",
            "available",
            "larger mesh.size",
            "--force",
        ] {
            assert!(lines[0].contains(needle), "`{needle}` missing: {lines:?}");
        }
        // Meshing 3.6e8 cells would take minutes (and the memory); the check takes well under.
        assert!(t.elapsed() < Duration::from_secs(60), "{:?}", t.elapsed());
        assert!(!dir.join("summary.json").exists());
    }
}

#[test]
fn force_skips_the_check() {
    // With --force the run goes on to the mesher, whose own limit (2e8 triangles estimated)
    // refuses this size at once: a different message, so the memory check was passed.
    let dir = out_dir("memory_forced");
    let o = run_args(
        1,
        &[
            "cases/elastic-mms.toml",
            "--out",
            dir.to_str().unwrap(),
            "--set",
            HUGE,
            "--force",
        ],
    );
    let lines = error_lines(&o);
    assert_eq!(o.status.code(), Some(2), "{lines:?}");
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].contains("triangles (limit"), "{lines:?}");
    assert!(!lines[0].contains("--force"), "{lines:?}");
}

#[test]
fn a_normal_run_prints_nothing_about_memory() {
    let dir = out_dir("memory_normal");
    let o = run_args(
        1,
        &["cases/elastic-mms.toml", "--out", dir.to_str().unwrap()],
    );
    assert!(o.status.success());
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A shipped case with overrides.
fn case(name: &str, sets: &[&str]) -> fracporo::case::Case {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    fracporo::case::load(&repo().join("cases").join(name), &sets).expect("case loads")
}

/// Peak RSS measured with GNU time (`Maximum resident set size`, KiB; the largest rank on 2
/// ranks) and the cells of the mesh, for shipped cases on this machine (2026-12-22).
const MEASURED: &[(&str, &[&str], usize, u64, f64)] = &[
    (
        "elastic-mms.toml",
        &["mesh.size=0.00625"],
        1,
        91953,
        157844.0,
    ),
    (
        "elastic-mms.toml",
        &["mesh.size=0.003125"],
        1,
        366918,
        490664.0,
    ),
    (
        "elastic-mms.toml",
        &["mesh.size=0.003125"],
        2,
        366918,
        318380.0,
    ),
    ("poro-mms.toml", &["mesh.size=0.00625"], 1, 91953, 335604.0),
    (
        "poro-mms.toml",
        &["mesh.size=0.003125"],
        2,
        366918,
        725824.0,
    ),
    (
        "four-fractures-conductive.toml",
        &["mesh.size=0.04"],
        1,
        359891,
        1380676.0,
    ),
    (
        "four-fractures-conductive.toml",
        &["mesh.size=0.04"],
        2,
        359891,
        991160.0,
    ),
    (
        "flow-hydrostatic.toml",
        &["mesh.size=0.01"],
        1,
        359217,
        301008.0,
    ),
    (
        "flow-hydrostatic.toml",
        &["mesh.size=0.01"],
        2,
        359217,
        248000.0,
    ),
    (
        "flow-hydrostatic.toml",
        &["mesh.size=0.005"],
        1,
        1434685,
        1097216.0,
    ),
];

#[test]
fn the_estimate_is_within_a_factor_two_of_measured_runs() {
    for &(name, sets, ranks, cells, rss_kib) in MEASURED {
        let c = case(name, sets);
        let est_cells = resources::expected_cells(&c).expect("a polygon case");
        let ratio = est_cells / cells as f64;
        assert!(
            (0.8..1.25).contains(&ratio),
            "{name} {sets:?}: {est_cells} cells for {cells}"
        );
        let peak = resources::peak_bytes_per_rank(PhysicsKind::of(&c), est_cells, ranks);
        let measured = rss_kib * 1024.0;
        let r = peak / measured;
        assert!(
            (0.5..2.0).contains(&r),
            "{name} {sets:?} on {ranks}: {peak:.3e} B for {measured:.3e}"
        );
    }
}

#[test]
fn the_verdict_compares_all_ranks_with_the_available_memory() {
    let c = case("elastic-mms.toml", &["mesh.size=0.003125"]);
    let cells = resources::expected_cells(&c).unwrap();
    let one = resources::peak_bytes_per_rank(PhysicsKind::Mechanics, cells, 1);
    assert!(resources::memory_verdict(&c, cells, 1, 1.01 * one).is_none());
    let msg = resources::memory_verdict(&c, cells, 1, 0.99 * one).expect("refused");
    assert!(
        msg.contains("mesh.size = 0.003125") && msg.contains("--force"),
        "{msg}"
    );
    // Two ranks on the node need more in all than one (each holds the whole mesh).
    let two = 2.0 * resources::peak_bytes_per_rank(PhysicsKind::Mechanics, cells, 2);
    assert!(two > one);
    assert!(resources::memory_verdict(&c, cells, 2, 0.99 * two).is_some());
}

#[test]
fn the_cell_estimate_follows_the_mesher_with_refine_discs() {
    // Shipped cases whose [[mesh.refine]] discs hold much of the mesh, and one without.
    for name in [
        "sneddon.toml",
        "flow-wells.toml",
        "lamb-single-crack.toml",
        "two-wells-conductive.toml",
        "cubic-law-injection.toml",
        "elastic-mms.toml",
    ] {
        let c = case(name, &[]);
        let est = resources::expected_cells(&c).expect("a polygon case");
        let mesh = fracporo::mesh::build_mesh(&c).expect("mesh");
        let ratio = est / mesh.num_cells() as f64;
        println!(
            "{name}: estimate {est:.0}, mesh {} (x{ratio:.2})",
            mesh.num_cells()
        );
        assert!(
            (0.7..1.3).contains(&ratio),
            "{name}: {est} for {}",
            mesh.num_cells()
        );
    }
}
