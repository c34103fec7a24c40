//! A run owns its output directory: what the directory says is what the last run did. A shorter
//! rerun leaves none of the earlier files, a failed run says `failed: ...` and leaves no earlier
//! result that looks current, SIGTERM ends a run as `interrupted`, and a second run into a
//! directory in use is refused.

mod common;

use common::{command, out_dir, repo, summary};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(ranks: usize, case: &str, out: &Path, args: &[&str]) -> Child {
    command(ranks, &repo().join(case), out, args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn fracporo")
}

fn run(ranks: usize, case: &str, out: &Path, args: &[&str]) -> std::process::Output {
    spawn(ranks, case, out, args)
        .wait_with_output()
        .expect("wait")
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Waits until `cond` holds, at most `limit`.
fn wait_for(limit: Duration, cond: impl Fn() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

#[test]
fn a_shorter_rerun_leaves_none_of_the_earlier_files() {
    for ranks in [1, 2] {
        let out = out_dir(&format!("run-dir-shorter-{ranks}"));
        // An output at every step: about 50 steps, then 4.
        let every_step = ["--set", "time.output_times=[]"];
        let o = run(ranks, "cases/terzaghi.toml", &out, &every_step);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let before = files(&out);
        assert!(before.iter().any(|f| f.contains("_0010")), "{before:?}");
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        let shorter = ["--set", "time.output_times=[]", "--set", "time.end=0.02"];
        let o = run(ranks, "cases/terzaghi.toml", &out, &shorter);
        assert!(o.status.success());
        let s = summary(&out);
        assert_eq!(s["status"], "ok");
        let outputs = s["steps"].as_u64().unwrap() as usize; // the undrained step and the others
        assert!(outputs < 10, "{s}");
        let after = files(&out);
        for f in &after {
            let stale = (outputs..60).any(|k| f.contains(&format!("_{k:04}")));
            assert!(!stale, "stale {f}: {after:?}");
        }
        assert!(
            after.contains(&"notes.txt".to_string()),
            "other files are kept"
        );
        assert!(
            !after.iter().any(|f| f.starts_with(".fracporo.lock")),
            "lock removed"
        );
    }
}

#[test]
fn a_failed_run_says_so_and_leaves_no_earlier_result() {
    let out = out_dir("run-dir-failed");
    // A static scene, then a failed static solve into the same directory.
    assert!(run(1, "cases/elastic-mms.toml", &out, &[]).status.success());
    assert!(out.join("elastic-mms.pvd").exists());
    let o = run(
        1,
        "cases/elastic-mms.toml",
        &out,
        &["-ksp_max_it", "1", "-ksp_rtol", "1e-14"],
    );
    assert_eq!(o.status.code(), Some(1));
    let s = summary(&out);
    assert!(s["status"].as_str().unwrap().starts_with("failed: "), "{s}");
    assert!(
        !files(&out)
            .iter()
            .any(|f| f.ends_with(".vtu") || f.ends_with(".pvd")),
        "{:?}",
        files(&out)
    );
    // A coupled scene whose undrained step fails, after a run that succeeded.
    let out = out_dir("run-dir-failed-undrained");
    assert!(run(2, "cases/terzaghi.toml", &out, &[]).status.success());
    let o = run(
        2,
        "cases/terzaghi.toml",
        &out,
        &["-ksp_max_it", "1", "-ksp_rtol", "1e-14"],
    );
    assert_eq!(o.status.code(), Some(1));
    let s = summary(&out);
    let status = s["status"].as_str().unwrap();
    assert!(status.starts_with("failed: the undrained step"), "{status}");
    assert!(!files(&out)
        .iter()
        .any(|f| f.ends_with(".vtu") || f.ends_with(".pvtu") || f.ends_with(".pvd")));
}

#[test]
fn sigterm_ends_a_run_as_interrupted() {
    for ranks in [1, 2] {
        let out = out_dir(&format!("run-dir-sigterm-{ranks}"));
        let long = [
            "--set",
            "time.steps=100000",
            "--set",
            "time.output_times=[0.01, 40]",
        ];
        let child = spawn(ranks, "cases/terzaghi.toml", &out, &long);
        let pid = child.id();
        let started = wait_for(Duration::from_secs(60), || {
            std::fs::read_to_string(out.join("summary.json"))
                .is_ok_and(|t| t.contains("\"steps\": "))
                && out.join("terzaghi_0001.vtu").exists()
                || out.join("terzaghi_0001.pvtu").exists()
        });
        assert!(started, "the run wrote its first outputs");
        let status = summary(&out)["status"].clone();
        assert_eq!(status, "running");
        let kill = Command::new("kill")
            .args(["-TERM", &pid.to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let o = child.wait_with_output().unwrap();
        assert!(!o.status.success(), "an interrupted run fails");
        let s = summary(&out);
        assert_eq!(s["status"], "interrupted", "{ranks} ranks: {s}");
        assert!(!out.join(".fracporo.lock").exists(), "lock removed");
        // The PVD lists only files that exist.
        let pvd = std::fs::read_to_string(out.join("terzaghi.pvd")).unwrap();
        for f in pvd
            .split("file=\"")
            .skip(1)
            .map(|r| r.split('"').next().unwrap())
        {
            assert!(out.join(f).exists(), "{f} listed but missing");
        }
    }
}

#[test]
fn a_second_run_into_a_directory_in_use_is_refused() {
    let out = out_dir("run-dir-concurrent");
    let long = ["--set", "time.growth=1.0", "--set", "time.first_step=0.05"];
    let first = spawn(1, "cases/terzaghi.toml", &out, &long);
    assert!(wait_for(Duration::from_secs(60), || out
        .join(".fracporo.lock")
        .exists()));
    let o = run(2, "cases/terzaghi.toml", &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("is in use by another run"), "{err}");
    let o = first.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "the first run is not disturbed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&out);
    assert_eq!(s["status"], "ok");
    let steps = s["steps"].as_u64().unwrap();
    assert!(
        steps > 800,
        "the undrained step and about 847 steps of 0.05 s: {steps}"
    );
}
