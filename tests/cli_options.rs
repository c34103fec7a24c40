//! PETSc options on the command line: a warning at the end of the run for every option the user
//! gave that nothing used (with the closest known name), nothing for a clean run, and bad options
//! (a missing options file, an unknown KSP or PC type, an empty `--out`) as one-line input errors
//! with exit code 2, on 1 and 2 ranks. Every child runs under `timeout`, so a hang fails the test.

mod common;
use common::*;
use std::process::Output;

/// Runs `fracporo run ARGS... -skip_petscrc` on `ranks` ranks with a 180 s limit.
fn run_args(ranks: usize, args: &[&str]) -> Output {
    run_limited(ranks, args, 180, &["PETSC_OPTIONS"])
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// fracporo's own lines of stderr (mpirun adds a banner when a rank exits with a non-zero code).
fn own_lines(o: &Output) -> Vec<String> {
    stderr(o)
        .lines()
        .filter(|l| l.starts_with("error:") || l.starts_with("warning:") || l.contains("PETSC"))
        .map(str::to_string)
        .collect()
}

fn out(name: &str, ranks: usize) -> String {
    out_dir(&format!("options_{name}_{ranks}"))
        .to_string_lossy()
        .into_owned()
}

#[test]
fn a_misspelt_option_is_named_with_the_closest_known_one() {
    for ranks in [1, 2] {
        let dir = out("misspelt", ranks);
        let o = run_args(
            ranks,
            &[
                "cases/elastic-mms.toml",
                "--out",
                &dir,
                "-ksp_rtoll",
                "1e-8",
            ],
        );
        assert!(o.status.success(), "run failed: {}", stderr(&o));
        let lines = own_lines(&o);
        assert_eq!(lines.len(), 1, "one warning on {ranks} rank(s): {lines:?}");
        assert!(lines[0].starts_with("warning:"), "{lines:?}");
        assert!(lines[0].contains("-ksp_rtoll 1e-8"), "{lines:?}");
        assert!(lines[0].contains("did you mean -ksp_rtol?"), "{lines:?}");
    }
}

#[test]
fn several_unused_options_give_a_line_each() {
    let dir = out("several", 1);
    let o = run_args(
        1,
        &[
            "cases/elastic-mms.toml",
            "--out",
            &dir,
            "-ksp_monitr",
            "-fieldsplit_u_ksp_rtl",
            "1",
            "-zzqq_nothing",
        ],
    );
    assert!(o.status.success(), "run failed: {}", stderr(&o));
    let lines = own_lines(&o);
    assert_eq!(lines.len(), 3, "{lines:?}");
    let find = |n: &str| {
        lines
            .iter()
            .find(|l| l.contains(n))
            .cloned()
            .unwrap_or_default()
    };
    assert!(
        find("-ksp_monitr").contains("did you mean -ksp_monitor?"),
        "{lines:?}"
    );
    assert!(
        find("-fieldsplit_u_ksp_rtl").contains("did you mean -fieldsplit_u_ksp_rtol?"),
        "{lines:?}"
    );
    assert!(!find("-zzqq_nothing").contains("did you mean"), "{lines:?}");
}

#[test]
fn a_clean_run_warns_about_nothing() {
    // The recipes set many defaults this run does not use; they are not the user's.
    for (case, ranks) in [("cases/elastic-mms.toml", 1), ("cases/poro-mms.toml", 2)] {
        let dir = out("clean", ranks);
        let o = run_args(ranks, &[case, "--out", &dir, "-ksp_rtol", "1e-9"]);
        assert!(o.status.success(), "run failed: {}", stderr(&o));
        assert_eq!(
            own_lines(&o),
            Vec::<String>::new(),
            "{case} on {ranks} rank(s)"
        );
        assert!(stderr(&o).trim().is_empty(), "stderr: {}", stderr(&o));
    }
}

/// Asserts exit code 2 and a single `error:` line containing every needle.
fn expect_input_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    let lines = own_lines(o);
    assert_eq!(lines.len(), 1, "one line expected: {err}");
    assert!(lines[0].starts_with("error:"), "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "`{n}` missing: {err}");
    }
}

#[test]
fn a_missing_options_file_is_an_input_error() {
    for ranks in [1, 2] {
        let dir = out("nofile", ranks);
        let o = run_args(
            ranks,
            &[
                "cases/elastic-mms.toml",
                "--out",
                &dir,
                "-options_file",
                "petsc-options/no-such.opts",
            ],
        );
        expect_input_error(&o, &["-options_file", "petsc-options/no-such.opts"]);
    }
}

#[test]
fn unknown_solver_types_are_input_errors() {
    let cases = [
        (
            "-ksp_type",
            "nonsense",
            "KSP type",
            "cases/elastic-mms.toml",
        ),
        (
            "-pc_type",
            "hypree",
            "did you mean `-pc_type hypre`",
            "cases/elastic-mms.toml",
        ),
        (
            "-fieldsplit_u_pc_type",
            "nonsense",
            "PC type",
            "cases/poro-mms.toml",
        ),
    ];
    for ranks in [1, 2] {
        for (key, value, needle, case) in cases {
            let dir = out("badtype", ranks);
            let o = run_args(ranks, &[case, "--out", &dir, key, value]);
            expect_input_error(&o, &[key, value, needle]);
        }
    }
}

#[test]
fn an_empty_out_is_an_input_error() {
    for ranks in [1, 2] {
        let o = run_args(ranks, &["cases/elastic-mms.toml", "--out", ""]);
        expect_input_error(&o, &["--out", "DIR"]);
        let o = run_args(ranks, &["cases/elastic-mms.toml", "--out="]);
        expect_input_error(&o, &["--out"]);
    }
}
