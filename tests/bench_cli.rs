//! `fracporo bench` end to end: the quick elastic-MMS ladder (CSV rows and columns, PNGs decode,
//! report), a bad case path (exit 2, names the file), a failing point recorded as failed, and a
//! point on 2 ranks under mpirun.

mod common;
use common::*;
use std::path::Path;
use std::process::{Command, Output};

fn bench(args: &[&str]) -> Output {
    Command::new(bin())
        .current_dir(repo())
        .arg("bench")
        .args(args)
        .output()
        .expect("spawn fracporo bench")
}

fn show(o: &Output) -> String {
    format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Header and rows of a CSV without quoted fields containing commas in the checked columns.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("work_precision.csv written");
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn col<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"));
    &row[i]
}

fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap_or_else(|_| panic!("{} written", path.display()));
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn write_ladder(dir: &Path, name: &str, text: &str) -> String {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn quick_elastic_mms_ladder_writes_csv_png_and_report() {
    let out = out_dir("bench_quick");
    let o = bench(&[
        "benches/elastic-mms.toml",
        "--quick",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", show(&o));
    let (header, rows) = read_csv(&out.join("work_precision.csv"));
    for c in [
        "point",
        "series",
        "status",
        "recipe",
        "ranks",
        "mesh.size",
        "dofs",
        "steps",
        "newton_iterations",
        "krylov_iterations",
        "wall_total_s",
        "wall_mesh_s",
        "wall_partition_s",
        "wall_assembly_s",
        "wall_preconditioner_setup_s",
        "wall_solve_s",
        "wall_output_s",
        "process_wall_s",
        "peak_rss_kb",
        "displacement_l2_rel",
        "message",
    ] {
        assert!(
            header.iter().any(|h| h == c),
            "missing column {c}: {header:?}"
        );
    }
    // 2 series x first 2 points.
    assert_eq!(rows.len(), 4, "rows: {rows:?}");
    for r in &rows {
        assert_eq!(r.len(), header.len());
        assert_eq!(col(&header, r, "status"), "ok");
        assert_eq!(col(&header, r, "ranks"), "1");
        assert!(col(&header, r, "dofs").parse::<u64>().unwrap() > 100);
        assert!(col(&header, r, "wall_total_s").parse::<f64>().unwrap() > 0.0);
        let e: f64 = col(&header, r, "displacement_l2_rel").parse().unwrap();
        assert!(e > 0.0 && e < 0.1, "error {e}");
    }
    let sizes: Vec<&str> = rows.iter().map(|r| col(&header, r, "mesh.size")).collect();
    assert_eq!(sizes, ["0.1", "0.05", "0.1", "0.05"]);
    assert_eq!(col(&header, &rows[0], "recipe"), "");
    assert_eq!(
        col(&header, &rows[2], "recipe"),
        "petsc-options/mechanics-direct.opts"
    );
    assert_eq!(col(&header, &rows[2], "krylov_iterations"), "1"); // LU: one application
                                                                  // Refining halves h: the error drops by about 4.
    let e0: f64 = col(&header, &rows[0], "displacement_l2_rel")
        .parse()
        .unwrap();
    let e1: f64 = col(&header, &rows[1], "displacement_l2_rel")
        .parse()
        .unwrap();
    assert!(e0 / e1 > 3.0, "{e0} / {e1}");
    for png in ["work_precision.png", "error_vs_dofs.png"] {
        let (w, h, rgb) = decode_png(&out.join(png));
        assert_eq!((w, h), (1000, 700));
        let coloured = rgb
            .chunks(3)
            .filter(|p| p[0].abs_diff(p[1]) > 60 || p[1].abs_diff(p[2]) > 60)
            .count();
        assert!(coloured > 200, "{png}: only {coloured} coloured pixels");
    }
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md written");
    assert!(
        report.contains("fracporo bench benches/elastic-mms.toml"),
        "{report}"
    );
    assert!(report.contains("--quick"));
    assert!(report.contains("| displacement_l2_rel") || report.contains("`displacement_l2_rel`"));
    assert_eq!(report.matches("| ok |").count(), 4, "{report}");
    for k in 0..4 {
        assert!(out.join(format!("point_{k}/summary.json")).is_file());
    }
}

#[test]
fn bad_case_path_is_a_clear_input_error() {
    let dir = out_dir("bench_bad_case");
    let ladder = write_ladder(
        &dir,
        "bad.toml",
        "case = \"cases/no-such-case.toml\"\nsizes = [0.1]\n",
    );
    let o = bench(&[&ladder, "--out", dir.join("out").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cases/no-such-case.toml"), "{err}");
    assert!(err.contains("bad.toml"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one-line error: {err}");
    assert!(!dir.join("out").exists(), "nothing run");
}

#[test]
fn ladder_input_errors_exit_2_and_name_file_and_key() {
    let dir = out_dir("bench_bad_ladder");
    let cases = [
        ("missing.toml", None, "missing.toml"),
        (
            "typo.toml",
            Some("case = \"cases/elastic-mms.toml\"\nsizez = [0.1]\n"),
            "sizez",
        ),
        (
            "zip.toml",
            Some("case = \"cases/elastic-mms.toml\"\nsizes = [0.1, 0.05]\nsteps = [1, 2, 3]\n"),
            "steps",
        ),
        (
            "repeat.toml",
            Some("case = \"cases/elastic-mms.toml\"\nrepeat = 0\nsizes = [0.1]\n"),
            "repeat",
        ),
        (
            "recipe.toml",
            Some("case = \"cases/elastic-mms.toml\"\nrecipe = \"petsc-options/nope.opts\"\nsizes = [0.1]\n"),
            "petsc-options/nope.opts",
        ),
    ];
    for (name, text, needle) in cases {
        let path = match text {
            Some(t) => write_ladder(&dir, name, t),
            None => dir.join(name).display().to_string(),
        };
        let o = bench(&[&path, "--out", dir.join("out").to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", show(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        assert_eq!(
            err.trim().lines().count(),
            1,
            "{name}: one-line error: {err}"
        );
    }
    let o = bench(&["--bogus"]);
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
}

/// `repeat = 2`: every point runs twice, in rounds (both directories kept), its row is its
/// fastest run, the CSV lists both runs' times, the report's speed-up table each round's ratio.
#[test]
fn repeated_points_keep_every_run_and_show_the_fastest() {
    let dir = out_dir("bench_repeat");
    let ladder = write_ladder(
        &dir,
        "rep.toml",
        "case = \"cases/elastic-mms.toml\"\ninterleave = true\nrepeat = 2\n\
         [[series]]\nname = \"one\"\nsizes = [0.1]\n\
         [[series]]\nname = \"two\"\nranks = 2\nsizes = [0.1]\n",
    );
    let perf = dir.join("perf.md");
    let o = bench(&[
        &ladder,
        "--out",
        dir.join("all").to_str().unwrap(),
        "--report",
        perf.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("[4/4]") && err.contains("(run 2 of 2)"),
        "{err}"
    );
    let out = dir.join("all").join("rep");
    let (header, rows) = read_csv(&out.join("work_precision.csv"));
    assert_eq!(rows.len(), 2, "one row per point: {rows:?}");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(col(&header, r, "runs"), "2");
        let each: Vec<f64> = col(&header, r, "wall_total_s_each_run")
            .split(';')
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(each.len(), 2, "{each:?}");
        let total: f64 = col(&header, r, "wall_total_s").parse().unwrap();
        assert_eq!(total, each[0].min(each[1]), "{each:?}");
        let chosen = col(&header, r, "dir");
        assert!(
            chosen == format!("point_{k}") || chosen == format!("point_{k}_run2"),
            "{chosen}"
        );
        for d in [format!("point_{k}"), format!("point_{k}_run2")] {
            assert!(out.join(&d).join("summary.json").is_file(), "{d}");
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("every run's time"), "{report}");
    assert!(report.contains("Every point ran 2 times"), "{report}");
    // The speed-up table: the fastest runs' ratio, and each round's.
    let perf = std::fs::read_to_string(&perf).unwrap();
    let row = perf
        .lines()
        .find(|l| l.starts_with("| 0 / 1 |"))
        .unwrap_or_else(|| panic!("no speed-up row: {perf}"));
    assert!(perf.contains("per round |"), "{perf}");
    let per = row.trim_end_matches(" |").rsplit(" | ").next().unwrap();
    let ratios: Vec<f64> = per.split(", ").map(|x| x.parse().unwrap()).collect();
    assert_eq!(ratios.len(), 2, "{row}");
    assert!(ratios.iter().all(|r| *r > 0.0), "{row}");
}

#[test]
fn failing_point_is_recorded_and_the_ladder_goes_on() {
    let dir = out_dir("bench_failing_point");
    let case = repo().join("cases/elastic-mms.toml");
    let ladder = write_ladder(
        &dir,
        "fail.toml",
        &format!(
            "title = \"one bad point\"\ncase = {:?}\nerrors = [\"displacement_l2_rel\"]\n\
             [[points]]\nset = {{ \"mesh.size\" = \"coarse\" }}\n\
             [[points]]\nset = {{ mesh.size = 0.1 }}\n",
            case.display().to_string()
        ),
    );
    let out = dir.join("out");
    let o = bench(&[&ladder, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", show(&o));
    let (header, rows) = read_csv(&out.join("work_precision.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!(col(&header, &rows[0], "status"), "failed");
    assert_eq!(col(&header, &rows[0], "exit_code"), "2");
    assert_eq!(col(&header, &rows[0], "dofs"), "");
    let msg = col(&header, &rows[0], "message");
    assert!(msg.contains("mesh.size"), "message: {msg}");
    assert_eq!(col(&header, &rows[1], "status"), "ok");
    assert!(
        col(&header, &rows[1], "displacement_l2_rel")
            .parse::<f64>()
            .unwrap()
            > 0.0
    );
    decode_png(&out.join("work_precision.png"));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("1 failed"), "{report}");
    assert!(report.contains("failed: exit code 2"), "{report}");
}

#[test]
fn a_point_runs_on_2_ranks_under_mpirun() {
    let dir = out_dir("bench_two_ranks");
    let case = repo().join("cases/elastic-mms.toml");
    let ladder = write_ladder(
        &dir,
        "ranks.toml",
        &format!(
            "case = {:?}\nrecipe = \"petsc-options/mechanics-direct.opts\"\nsizes = [0.1]\n",
            case.display().to_string()
        ),
    );
    let out = dir.join("out");
    let o = bench(&[&ladder, "--ranks", "2", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", show(&o));
    let (header, rows) = read_csv(&out.join("work_precision.csv"));
    assert_eq!(rows.len(), 1);
    assert_eq!(col(&header, &rows[0], "ranks"), "2");
    let s = summary(&out.join("point_0"));
    assert_eq!(num(&s, &["ranks"]), 2.0);
}

/// PNG colour type byte of the IHDR chunk (3 = indexed).
fn png_colour_type(path: &Path) -> u8 {
    let bytes = std::fs::read(path).unwrap_or_else(|_| panic!("{} written", path.display()));
    assert_eq!(&bytes[1..4], b"PNG");
    bytes[25]
}

#[test]
fn all_ladders_of_a_directory_make_one_report_with_solver_figures() {
    let dir = out_dir("bench_all");
    let benches = dir.join("benches");
    let case = |c: &str| format!("{:?}", repo().join(c).display().to_string());
    write_ladder(
        &benches,
        "a-elastic.toml",
        &format!(
            "title = \"elastic probe\"\ncase = {}\nerrors = [\"displacement_l2_rel\"]\n\
             options = [\"-log_view\", \"-mat_view\", \"::ascii_info\", \
             \"-pc_hypre_boomeramg_print_statistics\"]\n\
             [[series]]\nname = \"one\"\nsizes = [0.1, 0.05, 0.025]\n\
             [[series]]\nname = \"two\"\nranks = 2\nsizes = [0.1]\n",
            case("cases/elastic-mms.toml")
        ),
    );
    write_ladder(
        &benches,
        "b-fracture.toml",
        &format!(
            "case = {}\nqoi_errors = [\"inflow_left\"]\nerrors = [\"inflow_left_vs_finest\"]\n\
             set = {{ \"flow.cell_centre\" = \"centroid\" }}\nsizes = [0.22, 0.11]\n",
            case("cases/fracture-parallel-flow.toml")
        ),
    );
    std::fs::write(benches.join("README.md"), "not a ladder").unwrap();
    std::fs::create_dir_all(benches.join("cases")).unwrap();
    let out = dir.join("out");
    let report = out.join("docs/perf.md");
    std::fs::create_dir_all(report.parent().unwrap()).unwrap();
    let notes = "<!-- notes: hand-written, kept when this file is regenerated -->\nMY NOTES\n\
                 <!-- end of notes -->";
    std::fs::write(&report, format!("old text\n{notes}\nold tail\n")).unwrap();
    let args = [
        "--all",
        "--quick",
        "--benches",
        benches.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ];
    let o = bench(&args);
    assert!(o.status.success(), "{}", show(&o));
    let text = std::fs::read_to_string(&report).expect("report written");
    assert!(text.contains(notes), "notes kept:\n{text}");
    assert!(!text.contains("old text"), "{text}");
    assert!(text.contains("fracporo bench --all --benches"), "{text}");
    assert!(
        text.contains("## elastic probe") && text.contains("## b-fracture"),
        "{text}"
    );
    assert!(text.contains("## Scale summary"), "{text}");
    for png in ["a-elastic.png", "b-fracture.png"] {
        let p = out.join("docs/perf").join(png);
        assert!(text.contains(&format!("](perf/{png})")), "{png} linked");
        assert_eq!(png_colour_type(&p), 3, "{png} is paletted");
        let (w, h, _) = decode_png(&p);
        assert_eq!((w, h), (1000, 700));
        assert!(std::fs::metadata(&p).unwrap().len() < 60_000, "{png} small");
    }
    // Quick: 2 points of series "one", 1 of "two"; the probe columns come from PETSc's output.
    let (header, rows) = read_csv(&out.join("a-elastic/work_precision.csv"));
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(col(&header, r, "status"), "ok");
        let nnz: u64 = col(&header, r, "mat_nonzeros").parse().unwrap();
        let dofs: u64 = col(&header, r, "dofs").parse().unwrap();
        assert!(
            nnz > 5 * dofs && nnz < 40 * dofs,
            "nnz {nnz} for {dofs} DOFs"
        );
        assert_eq!(col(&header, r, "mat_bs"), "2");
        let oc: f64 = col(&header, r, "amg_operator_complexity").parse().unwrap();
        let cc: f64 = col(&header, r, "amg_cycle_complexity").parse().unwrap();
        assert!(oc >= 1.0 && cc >= oc, "complexities {oc} {cc}");
        assert_eq!(col(&header, r, "ev_FpJacobian_n"), "1");
        for c in [
            "ev_KSPSolve_s",
            "bound_s",
            "solve_over_bound",
            "kernel_bytes",
            "kernel_s",
            "kernel_bound_s",
            "kernel_over_bound",
            "kernel_share",
            "triad_gbs",
            "cpu_s",
            "cpu_per_rank",
        ] {
            let v: f64 = col(&header, r, c).parse().unwrap();
            assert!(v > 0.0 && v.is_finite(), "{c} = {v}");
        }
        let its: f64 = col(&header, r, "krylov_iterations").parse().unwrap();
        let kn: f64 = col(&header, r, "krylov_per_newton_max").parse().unwrap();
        assert_eq!(kn, its, "one Newton step");
    }
    // On 1 rank the kernels (CG's products and vector updates) are a part of the solve.
    for r in &rows[..2] {
        let share: f64 = col(&header, r, "kernel_share").parse().unwrap();
        assert!(share < 1.0, "kernels {share} of KSPSolve");
    }
    assert_eq!(col(&header, &rows[0], "mat_type"), "seqaij");
    assert_eq!(col(&header, &rows[2], "mat_type"), "mpiaij");
    assert_eq!(
        col(&header, &rows[0], "mat_nonzeros"),
        col(&header, &rows[2], "mat_nonzeros"),
        "same mesh on 1 and 2 ranks"
    );
    assert!(text.contains("| 0 / 2 | two |"), "speed-up row:\n{text}");
    // Self-convergence: the coarse point has an error against the finest, the finest none.
    let (header, rows) = read_csv(&out.join("b-fracture/work_precision.csv"));
    assert_eq!(rows.len(), 2);
    let e: f64 = col(&header, &rows[0], "inflow_left_vs_finest")
        .parse()
        .unwrap();
    assert!(e > 0.0 && e < 0.1, "{e}");
    assert_eq!(col(&header, &rows[1], "inflow_left_vs_finest"), "");
    assert_eq!(
        col(&header, &rows[1], "mat_nonzeros"),
        "",
        "no -mat_view asked"
    );

    // --reuse rebuilds everything from the point directories without running anything.
    let csv_a = std::fs::read_to_string(out.join("a-elastic/work_precision.csv")).unwrap();
    let summary0 = out.join("a-elastic/point_0/summary.json");
    let mtime = |p: &Path| std::fs::metadata(p).unwrap().modified().unwrap();
    let before = mtime(&summary0);
    std::fs::remove_file(&report).unwrap();
    let mut reuse = args.to_vec();
    reuse.push("--reuse");
    let o = bench(&reuse);
    assert!(o.status.success(), "{}", show(&o));
    assert_eq!(mtime(&summary0), before, "no point ran again");
    let again = std::fs::read_to_string(&report).expect("report rebuilt");
    assert!(again.contains("## elastic probe") && again.contains("| 0 / 2 | two |"));
    assert_eq!(
        std::fs::read_to_string(out.join("a-elastic/work_precision.csv")).unwrap(),
        csv_a,
        "the same CSV from the same point directories"
    );
    // A ladder that changed since the run does not silently take the old directories.
    let a = benches.join("a-elastic.toml");
    let text = std::fs::read_to_string(&a).unwrap();
    std::fs::write(&a, text.replace("[0.1, 0.05, 0.025]", "[0.2, 0.05, 0.025]")).unwrap();
    let o = bench(&reuse);
    assert_eq!(o.status.code(), Some(1), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--reuse") && err.contains("mesh.size=0.2"),
        "{err}"
    );
}

#[test]
fn triad_prints_a_bandwidth_and_bad_ladder_directory_is_an_input_error() {
    let o = bench(&["--triad"]);
    assert!(o.status.success(), "{}", show(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let gbs: Vec<f64> = text
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    assert!(text.contains("GB/s on 1 thread"), "{text}");
    assert!(gbs.iter().any(|g| *g > 0.1), "{text}");
    let o = bench(&["--all", "--benches", "no/such/benches"]);
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no/such/benches") && err.contains("--benches"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
