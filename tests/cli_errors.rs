//! Bad input: each gives a one-line error naming the problem, a non-zero exit code, and no panic.

mod common;
use common::*;
use std::path::Path;

fn write_case(name: &str, text: &str) -> std::path::PathBuf {
    let dir = out_dir(&format!("bad_case_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const GOOD: &str = r#"
[domain]
vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
[domain.parts]
bottom = [0]
right = [1]
top = [2]
left = [3]
[mesh]
size = 0.2
[material]
young_modulus = 1.0e9
poisson_ratio = 0.3
[[boundary]]
part = "bottom"
ux = 0.0
uy = 0.0
[[boundary]]
part = "top"
traction = [0.0, -1.0e6]
"#;

fn expect_error(case: &Path, args: &[&str], needles: &[&str]) -> String {
    let stem = case
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let out = out_dir(&format!("bad_out_{stem}_{}", args.len()));
    let o = run(1, case, &out, args);
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(
        o.status.code(),
        Some(2),
        "expected exit code 2, got {:?}; stderr: {stderr}",
        o.status.code()
    );
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected a one-line error, got:\n{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "error does not mention `{n}`: {stderr}");
    }
    // Refused before the run took its directory: no summary; after: the summary says why.
    if let Ok(text) = std::fs::read_to_string(out.join("summary.json")) {
        let s: serde_json::Value = serde_json::from_str(&text).expect("summary is JSON");
        let status = s["status"].as_str().unwrap_or_default();
        let why = lines[0].trim_start_matches("error: ");
        assert_eq!(
            status,
            format!("failed: {why}"),
            "the summary of a failed input"
        );
    }
    println!("{}", lines[0]);
    stderr
}

#[test]
fn the_good_case_runs() {
    let p = write_case("good.toml", GOOD);
    run_ok(1, &p, &out_dir("good_out"), &[]);
}

#[test]
fn missing_case_file() {
    expect_error(
        Path::new("does/not/exist.toml"),
        &[],
        &["does/not/exist.toml", "No such file"],
    );
}

#[test]
fn misspelt_key() {
    let p = write_case(
        "misspelt.toml",
        &GOOD.replace("young_modulus", "young_modulu"),
    );
    expect_error(&p, &[], &["young_modulu", "misspelt.toml", "young_modulus"]);
}

#[test]
fn negative_young_modulus() {
    let p = write_case(
        "negative.toml",
        &GOOD.replace("young_modulus = 1.0e9", "young_modulus = -1.0e9"),
    );
    expect_error(&p, &[], &["material.young_modulus", "negative.toml"]);
    // The same through an override names the override.
    let p = write_case("good2.toml", GOOD);
    expect_error(
        &p,
        &["--set", "material.young_modulus=-5"],
        &["material.young_modulus"],
    );
}

#[test]
fn self_intersecting_domain() {
    let p = write_case(
        "bowtie.toml",
        &GOOD.replace(
            "[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]",
            "[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]",
        ),
    );
    expect_error(
        &p,
        &[],
        &["intersects itself", "domain.vertices", "bowtie.toml"],
    );
}

#[test]
fn only_tractions_leaves_a_rigid_body_mode() {
    // No displacement condition at all.
    let p = write_case(
        "tractions.toml",
        &GOOD.replace("ux = 0.0\nuy = 0.0", "traction = [0.0, 1.0e6]"),
    );
    expect_error(&p, &[], &["tractions.toml"]);
    // Rollers in one direction only: the body can still slide along x.
    let p = write_case(
        "rollers.toml",
        &GOOD.replace("ux = 0.0\nuy = 0.0", "uy = 0.0"),
    );
    let e = expect_error(&p, &[], &["rigid-body", "translation in x", "rollers.toml"]);
    assert!(e.contains("ux"), "the fix should name ux: {e}");
}

#[test]
fn unknown_option_and_missing_case_argument() {
    let o = std::process::Command::new(bin())
        .args(["run"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing case file"));
    let o = std::process::Command::new(bin())
        .args(["run", "x.toml", "--frobnicate"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = std::process::Command::new(bin())
        .args(["--help"])
        .output()
        .unwrap();
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("--set KEY=VALUE"));
}
