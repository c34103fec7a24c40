//! `fracporo validate`: the table's row against the run's own summary.json, a missed target, and
//! bad input (an unknown key in the row file, a missing case file, a key the summary lacks).

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Writes `rows` as a row file in a fresh directory; returns (row file, table, work directory).
fn setup(name: &str, rows: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = out_dir(&format!("validate_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("rows.toml");
    std::fs::write(&file, rows).unwrap();
    (file, dir.join("validation.md"), dir.join("work"))
}

fn validate(file: &Path, md: &Path, work: &Path, extra: &[&str]) -> Output {
    Command::new(bin())
        .current_dir(repo())
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .arg("validate")
        .arg(file)
        .arg("--out")
        .arg(md)
        .arg("--work")
        .arg(work)
        .args(extra)
        .output()
        .expect("spawn fracporo validate")
}

/// The cells of the table rows of a generated markdown file.
fn table_rows(md: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(md)
        .expect("table written")
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            l.trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

fn close(cell: &str, exact: f64, digits: i32) -> bool {
    let x: f64 = cell
        .split_whitespace()
        .next()
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no number in `{cell}`"));
    (x - exact).abs() <= 0.5 * 10f64.powi(1 - digits) * exact.abs()
}

const MMS: &str = "case = \"cases/elastic-mms.toml\"\nset = { \"mesh.size\" = 0.1 }\n";

#[test]
fn a_row_shows_the_values_of_its_runs_summary() {
    let rows = format!(
        "[[row]]\n{MMS}quantity = \"displacement, relative L2 error\"\n\
         value = \"errors.displacement_l2_rel\"\nreference = \"exact solution\"\ntarget = 0.5\n"
    );
    let (file, md, work) = setup("one_row", &rows);
    for ranks in [1, 2] {
        let o = validate(&file, &md, &work, &["--ranks", &ranks.to_string()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{err}");
        let s = summary(&work.join("run_0"));
        assert_eq!(num(&s, &["ranks"]), ranks as f64);
        let t = table_rows(&md);
        assert_eq!(t.len(), 1, "{t:?}");
        let r = &t[0];
        assert_eq!(r[0], "`elastic-mms` (`mesh.size=0.1`)");
        assert!(r[1].contains("`errors.displacement_l2_rel`"), "{}", r[1]);
        assert_eq!(r[2], "exact solution");
        assert_eq!(r[3], "—");
        let e = num(&s, &["errors", "displacement_l2_rel"]);
        assert!(close(&r[4], e, 3), "error {} against {e}", r[4]);
        assert_eq!(r[5], "≤ 5e-1 pass");
        assert!(
            close(&r[6], num(&s, &["mesh", "h_max"]), 4),
            "h_max {}",
            r[6]
        );
        let dofs: f64 = s["dofs"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_f64().unwrap())
            .sum();
        assert_eq!(r[7], format!("{dofs}"));
        assert_eq!(r[8], ranks.to_string());
        let wall = num(&s, &["wall_time_s", "total"]);
        assert!(
            (r[9].parse::<f64>().unwrap() - wall).abs() <= 5e-4,
            "{} vs {wall}",
            r[9]
        );
        assert_eq!(r[10], "run_0");
        let text = std::fs::read_to_string(&md).unwrap();
        assert!(text.contains(&format!(
            "fracporo validate {} --out {} --work {} --ranks {ranks}",
            file.display(),
            md.display(),
            work.display()
        )));
        assert!(text.contains("at commit ") && text.contains(" UTC"));
    }
}

#[test]
fn a_missed_target_is_shown_and_gives_exit_code_1() {
    // Two rows on the same run: one run only. The strain energy against a number 1% off.
    let rows = format!(
        "[[row]]\n{MMS}quantity = \"strain energy\"\nvalue = \"qoi.strain_energy\"\n\
         reference = 1.0e4\nsource = \"a made-up reference\"\nunit = \"J/m\"\ntarget = 1e-3\n\n\
         [[row]]\n{MMS}quantity = \"max displacement in mm\"\nvalue = \"qoi.max_displacement\"\n\
         reference = 3.0\nscale = 1000.0\nerror = \"absolute\"\n"
    );
    let (file, md, work) = setup("target", &rows);
    let o = validate(&file, &md, &work, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("above its target 1e-3"), "{err}");
    assert!(!work.join("run_1").exists(), "rows on one run share it");
    let s = summary(&work.join("run_0"));
    let t = table_rows(&md);
    let w = num(&s, &["qoi", "strain_energy"]);
    assert_eq!(t[0][2], "10000 J/m (a made-up reference)");
    assert!(close(&t[0][3], w, 4), "{} vs {w}", t[0][3]);
    assert!(close(&t[0][4], (w - 1e4).abs() / 1e4, 3), "{}", t[0][4]);
    assert_eq!(t[0][5], "≤ 1e-3 **missed**");
    let u = num(&s, &["qoi", "max_displacement"]) * 1000.0;
    assert!(close(&t[1][3], u, 4), "{} vs {u}", t[1][3]);
    assert!(close(&t[1][4], (u - 3.0).abs(), 3), "{}", t[1][4]);
    assert_eq!(t[1][5], "—");
}

/// Runs a bad row file: exit code 2, one line on stderr, nothing run or written. Returns
/// (stderr, row file).
fn bad_input(name: &str, rows: &str) -> (String, PathBuf) {
    let (file, md, work) = setup(name, rows);
    let o = validate(&file, &md, &work, &[]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!md.exists() && !work.exists(), "nothing runs on bad input");
    (err, file)
}

#[test]
fn an_unknown_key_in_the_row_file_is_named_with_its_line() {
    let rows = format!(
        "[[row]]\n{MMS}quantity = \"q\"\nvalue = \"errors.displacement_l2_rel\"\n\
         refrence = \"exact\"\n"
    );
    let (err, file) = bad_input("unknown_key", &rows);
    let want = format!(
        "error: {}:6: unknown key `row.0.refrence`; did you mean `row.0.reference`?",
        file.display()
    );
    assert!(err.starts_with(&want), "{err}");
}

#[test]
fn a_missing_case_file_is_named_before_anything_runs() {
    let rows = "[[row]]\ncase = \"cases/no-such-case.toml\"\nquantity = \"q\"\n\
                value = \"errors.x\"\nreference = \"exact\"\n";
    let (err, file) = bad_input("missing_case", rows);
    let want = format!(
        "error: {}:2: case file `cases/no-such-case.toml` (`row.0.case`) not found",
        file.display()
    );
    assert!(err.starts_with(&want), "{err}");
}

#[test]
fn a_key_the_summary_lacks_fails_its_row_and_lists_the_keys_it_has() {
    let rows = format!(
        "[[row]]\n{MMS}quantity = \"q\"\nvalue = \"errors.pressure_l2_rel\"\nreference = \"exact\"\n"
    );
    let (file, md, work) = setup("missing_key", &rows);
    let o = validate(&file, &md, &work, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        line.contains("has no number `errors.pressure_l2_rel`; it has errors.displacement_energy_rel, errors.displacement_l2_rel"),
        "{line}"
    );
    let t = table_rows(&md);
    assert!(t[0][5].starts_with("**failed**: "), "{}", t[0][5]);
}
