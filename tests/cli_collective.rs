//! Errors are collective: a failure on some ranks only stops every rank, with one exit code and
//! one message, never a hang. Each stage boundary is made to fail on one rank by the test hook
//! `FRACPORO_FAULT=STAGE@RANK`, under `mpirun -n 2` and `-n 3`; the real reproductions (an output
//! path that is a file, which only rank 0 sees, and METIS refusing on rank 0) too.

mod common;

use common::{bin, out_dir, repo};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The stages `app::run` agrees on (`error::collective`), in order.
const STAGES: [&str; 9] = [
    "case",
    "mesh",
    "partition",
    "scene",
    "discretization",
    "solver",
    "output",
    "time loop",
    "summary",
];

/// Runs `mpirun -n RANKS fracporo run ARGS...` with `env`, killed after `limit`: (output, whether
/// it had to be killed).
fn run_limited(
    ranks: usize,
    args: &[&str],
    env: &[(&str, &str)],
    limit: Duration,
) -> (Output, bool) {
    let mut cmd = Command::new("mpirun");
    cmd.args([
        "--allow-run-as-root",
        "--oversubscribe",
        "-n",
        &ranks.to_string(),
        bin(),
        "run",
    ])
    .args(args)
    .arg("-skip_petscrc")
    .current_dir(repo())
    .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
    .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().expect("spawn mpirun");
    let start = Instant::now();
    let mut killed = false;
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            killed = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    (child.wait_with_output().expect("output"), killed)
}

/// The lines of fracporo's own (`error: `) messages in `stderr`.
fn error_lines(o: &Output) -> Vec<String> {
    String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.starts_with("error: "))
        .map(str::to_string)
        .collect()
}

#[test]
fn a_failure_on_one_rank_stops_every_rank_with_one_message() {
    let case = repo().join("cases/elastic-mms.toml");
    let case = case.to_str().unwrap();
    let mut checked = 0;
    for ranks in [2, 3] {
        for rank in [0, 1] {
            for stage in STAGES {
                let out = out_dir(&format!(
                    "collective-{ranks}-{rank}-{}",
                    stage.replace(' ', "-")
                ));
                let fault = format!("{stage}@{rank}");
                let args = [
                    case,
                    "--out",
                    out.to_str().unwrap(),
                    "--set",
                    "mesh.size=0.25",
                ];
                let (o, killed) = run_limited(
                    ranks,
                    &args,
                    &[("FRACPORO_FAULT", &fault)],
                    Duration::from_secs(120),
                );
                assert!(
                    !killed,
                    "{fault} on {ranks} ranks hung (killed after 120 s)"
                );
                assert_eq!(
                    o.status.code(),
                    Some(1),
                    "{fault} on {ranks} ranks: exit code"
                );
                let lines = error_lines(&o);
                assert_eq!(
                    lines,
                    [format!(
                        "error: failure injected by FRACPORO_FAULT={fault} at stage `{stage}` on rank {rank}"
                    )],
                    "{fault} on {ranks} ranks: one message, printed once"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 36);
}

#[test]
fn an_output_path_that_is_a_file_fails_on_every_rank() {
    let dir = out_dir("collective-file");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("not-a-directory");
    std::fs::write(&file, "x").unwrap();
    let case = repo().join("cases/elastic-mms.toml");
    let args = [case.to_str().unwrap(), "--out", file.to_str().unwrap()];
    for ranks in [2, 3] {
        let (o, killed) = run_limited(ranks, &args, &[], Duration::from_secs(120));
        assert!(!killed, "--out FILE on {ranks} ranks hung");
        assert_eq!(o.status.code(), Some(1));
        let lines = error_lines(&o);
        assert_eq!(lines.len(), 1, "one message: {lines:?}");
        assert!(
            lines[0].contains("cannot create output directory"),
            "{lines:?}"
        );
    }
}

#[test]
fn fewer_cells_than_ranks_is_an_input_error_on_every_rank() {
    let case = repo().join("cases/elastic-mms.toml");
    let out = out_dir("collective-two-cells");
    let args = [
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "mesh.size=10",
    ];
    let (o, killed) = run_limited(3, &args, &[], Duration::from_secs(120));
    assert!(!killed, "2 triangles on 3 ranks hung");
    assert_eq!(o.status.code(), Some(2));
    let lines = error_lines(&o);
    assert_eq!(
        lines,
        ["error: the mesh has 2 triangles, fewer than the 3 MPI ranks; refine the mesh or use fewer ranks"]
    );
}
