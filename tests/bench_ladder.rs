//! Ladder files: parsing, the compact forms (zip, product, broadcast), series defaults, `--quick`
//! and `--ranks`, the shipped ladders, and one-line errors.

use fracporo::bench::{parse_args, Ladder};
use std::path::PathBuf;

fn sets(l: &Ladder) -> Vec<Vec<(String, String)>> {
    l.points
        .iter()
        .map(|p| {
            p.sets
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

fn kv(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn zip_broadcasts_length_one_and_keeps_common_sets() {
    let l = Ladder::parse(
        "case = \"c.toml\"\nsizes = [0.1, 0.05]\nsteps = [10]\nset = { \"time.first_step\" = 1e-3 }\n",
        "z.toml",
    )
    .unwrap();
    assert_eq!(
        sets(&l),
        vec![
            kv(&[
                ("time.first_step", "0.001"),
                ("mesh.size", "0.1"),
                ("time.steps", "10")
            ]),
            kv(&[
                ("time.first_step", "0.001"),
                ("mesh.size", "0.05"),
                ("time.steps", "10")
            ]),
        ]
    );
    assert_eq!(l.points[0].series, "default");
    assert_eq!(l.points[0].ranks, 1);
    assert_eq!(l.title, "z");
}

#[test]
fn product_is_the_cartesian_product() {
    let l = Ladder::parse(
        "case = \"c.toml\"\ncombine = \"product\"\nsizes = [0.1, 0.05]\nsteps = [10, 20, 40]\n",
        "p.toml",
    )
    .unwrap();
    assert_eq!(l.points.len(), 6);
    assert_eq!(
        sets(&l)[4],
        kv(&[("mesh.size", "0.05"), ("time.steps", "20")])
    );
}

#[test]
fn series_inherit_defaults_and_points_override() {
    let text = r#"
title = "T"
case = "c.toml"
errors = ["pressure_l2_rel", "displacement_l2_rel"]
ranks = 2
recipe = "a.opts"
set = { "time.steps" = 5 }

[[series]]
sizes = [0.1, 0.05, 0.025]
vary = { "time.first_step" = [1e-2, 5e-3, 2.5e-3] }

[[series]]
name = "explicit"
recipe = "b.opts"
set = { "time.steps" = 7 }

[[series.points]]
set = { mesh = { size = 0.2 } }
ranks = 4

[[series.points]]
set = { "mesh.size" = 0.1 }
recipe = "c.opts"
"#;
    let l = Ladder::parse(text, "s.toml").unwrap();
    assert_eq!(l.title, "T");
    assert_eq!(l.errors, ["pressure_l2_rel", "displacement_l2_rel"]);
    assert_eq!(l.points.len(), 5);
    let p0 = &l.points[0];
    assert_eq!(p0.series, "a");
    assert_eq!(p0.recipe.as_deref(), Some("a.opts"));
    assert_eq!(p0.ranks, 2);
    assert_eq!(
        p0.sets,
        kv(&[
            ("time.steps", "5"),
            ("mesh.size", "0.1"),
            ("time.first_step", "0.01")
        ])
    );
    let p3 = &l.points[3];
    assert_eq!(p3.series, "explicit");
    assert_eq!(p3.index_in_series, 0);
    assert_eq!(p3.ranks, 4);
    assert_eq!(p3.recipe.as_deref(), Some("b.opts"));
    assert_eq!(p3.sets, kv(&[("time.steps", "7"), ("mesh.size", "0.2")]));
    assert_eq!(l.points[4].recipe.as_deref(), Some("c.opts"));
    assert_eq!(l.points[4].ranks, 2);

    let quick = l.selected(true, None);
    assert_eq!(quick.len(), 4);
    assert!(quick.iter().all(|p| p.index_in_series < 2));
    let all8 = l.selected(false, Some(8));
    assert_eq!(all8.len(), 5);
    assert!(all8.iter().all(|p| p.ranks == 8));
}

#[test]
fn errors_are_one_line_and_name_file_and_key() {
    let bad = [
        ("sizes = [0.1]\n", "case"),
        ("case = \"c\"\nsizes = [0.1]\nstepz = [1]\n", "stepz"),
        (
            "case = \"c\"\nsizes = [0.1, 0.2]\nsteps = [1, 2, 3]\n",
            "steps",
        ),
        ("case = \"c\"\nsizes = []\n", "sizes"),
        (
            "case = \"c\"\ncombine = \"cross\"\nsizes = [0.1]\n",
            "combine",
        ),
        ("case = \"c\"\n", "no points"),
        (
            "case = \"c\"\nvary = { \"mesh.size\" = 0.1 }\n",
            "vary.mesh.size",
        ),
        (
            "case = \"c\"\nsizes = [0.1]\n[[series]]\nsizes = [0.2]\n",
            "[[series]]",
        ),
        (
            "case = \"c\"\n[[series]]\nranks = 0\nsizes = [0.2]\n",
            "series.0.ranks",
        ),
    ];
    for (text, needle) in bad {
        let e = Ladder::parse(text, "bad.toml").unwrap_err();
        assert!(e.starts_with("bad.toml"), "{e}");
        assert!(e.contains(needle), "`{needle}` not in: {e}");
        assert!(!e.contains('\n'), "not one line: {e}");
    }
}

#[test]
fn shipped_ladders_parse_and_their_files_exist() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    std::env::set_current_dir(&repo).unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(repo.join("benches")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let rel = path.strip_prefix(&repo).unwrap();
            let l = Ladder::read(rel).unwrap();
            l.check_files().unwrap();
            assert!(!l.errors.is_empty(), "{}: give `errors`", rel.display());
            n += 1;
        }
    }
    assert!(n >= 1);
    let l = Ladder::read(std::path::Path::new("benches/elastic-mms.toml")).unwrap();
    assert_eq!(l.points.len(), 10);
    assert_eq!(l.selected(true, None).len(), 4);
    assert_eq!(
        l.points[5].recipe.as_deref(),
        Some("petsc-options/mechanics-direct.opts")
    );
    assert_eq!(l.points[9].sets, kv(&[("mesh.size", "0.00625")]));
}

#[test]
fn command_line_arguments() {
    let a = |v: &[&str]| parse_args(&v.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    let b = a(&["l.toml", "--quick", "--ranks", "3", "--out=o"])
        .unwrap()
        .unwrap();
    assert_eq!(b.ladder, PathBuf::from("l.toml"));
    assert!(b.quick);
    assert_eq!(b.ranks, Some(3));
    assert_eq!(b.out, Some(PathBuf::from("o")));
    assert!(a(&["--help"]).unwrap().is_none());
    assert!(a(&[]).unwrap_err().contains("missing ladder"));
    assert!(a(&["l.toml", "--ranks", "0"])
        .unwrap_err()
        .contains("--ranks"));
    assert!(a(&["l.toml", "--ranks"])
        .unwrap_err()
        .contains("needs a value"));
    assert!(a(&["l.toml", "m.toml"]).unwrap_err().contains("m.toml"));
    assert!(a(&["l.toml", "-x"]).unwrap_err().contains("-x"));
}

#[test]
fn petsc_options_accumulate_and_qoi_errors_parse() {
    let l = Ladder::parse(
        "case = \"c.toml\"\nqoi_errors = [\"inflow_left\"]\nerrors = [\"inflow_left_vs_finest\"]\n\
         options = [\"-log_view\"]\n\
         [[series]]\nname = \"a\"\nsizes = [0.1]\n\
         [[series]]\nname = \"b\"\noptions = [\"-mat_type\", \"baij\"]\nsizes = [0.1]\n\
         [[series.points]]\nset = { mesh.size = 0.05 }\noptions = [\"-ksp_monitor\"]\n",
        "o.toml",
    )
    .unwrap();
    assert_eq!(l.qoi_errors, ["inflow_left"]);
    assert!(!l.interleave);
    assert_eq!(l.points[0].options, ["-log_view"]);
    assert_eq!(l.points[1].options, ["-log_view", "-mat_type", "baij"]);
    assert_eq!(
        l.points[2].options,
        ["-log_view", "-mat_type", "baij", "-ksp_monitor"]
    );
    // The options follow the recipe on the child's command line, so they win.
    let line = fracporo::bench::command_line("fp", &l.points[1], std::path::Path::new("o"));
    assert_eq!(&line[line.len() - 3..], ["-log_view", "-mat_type", "baij"]);
    let e = Ladder::parse(
        "case = \"c\"\noptions = \"-log_view\"\nsizes = [0.1]\n",
        "o.toml",
    );
    assert!(e.unwrap_err().contains("o.toml"));
}

#[test]
fn the_scale_ladders_ask_petsc_for_the_solver_figures() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for name in ["scale-elastic-mms", "scale-four-fractures"] {
        let l = Ladder::read(&repo.join(format!("benches/{name}.toml"))).unwrap();
        for p in &l.points {
            for o in [
                "-log_view",
                "-mat_view",
                "-pc_hypre_boomeramg_print_statistics",
            ] {
                assert!(p.options.iter().any(|x| x == o), "{name}: {o} missing");
            }
        }
        assert!(
            l.points.iter().any(|p| p.ranks == 2),
            "{name}: a 2-rank series"
        );
        // Quick form: the two smallest meshes of each series.
        assert!(l.selected(true, None).len() <= 6);
    }
}

#[test]
fn interleave_runs_the_kth_points_of_all_series_together() {
    let text = "case = \"c.toml\"\ninterleave = true\n\
                [[series]]\nname = \"a\"\nsizes = [0.1, 0.05, 0.025]\n\
                [[series]]\nname = \"b\"\nsizes = [0.1, 0.05]\n";
    let l = Ladder::parse(text, "i.toml").unwrap();
    let order = |v: Vec<fracporo::bench::Point>| -> Vec<(String, usize)> {
        v.into_iter()
            .map(|p| (p.series, p.index_in_series))
            .collect()
    };
    let s = |n: &str, k: usize| (n.to_string(), k);
    assert_eq!(
        order(l.selected(false, None)),
        [s("a", 0), s("b", 0), s("a", 1), s("b", 1), s("a", 2)]
    );
    assert_eq!(
        order(l.selected(true, None)),
        [s("a", 0), s("b", 0), s("a", 1), s("b", 1)]
    );
    // The file order is kept in `points` (and without `interleave`).
    assert_eq!(l.points[2].series, "a");
    assert_eq!(l.points[3].series, "b");
}
