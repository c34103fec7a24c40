//! Direct Jacobian assembly into PETSc's storage (`solver::direct`, the default for AIJ matrices)
//! against the `MatSetValues` path (`-fp_assembly_setvalues`): the operators of every solve are
//! byte for byte the same (`-ksp_view_mat binary`), and so are the runs, on 1 and 2 ranks, for a
//! linear coupled scene with split-node fractures and the fixed-stress matrix, a nonlinear one (a
//! Jacobian per Newton iteration) and Terzaghi (many step lengths); the positions are searched
//! once per run (`FpSlotSearch`), or at every assembly with `-fp_assembly_direct_search` (the path
//! a changed pattern takes), with the same run.

mod common;
use common::*;

/// Runs `case` with `sets` and `options`, `-log_view` and the operator of every solve written to
/// `mat.bin` in the output directory; returns the summary, the counts of `FpJacobian`,
/// `FpSlotSearch` and `MatSetPreallCOO`, and the bytes of `mat.bin`.
fn run_case(
    ranks: usize,
    case: &str,
    name: &str,
    sets: &[&str],
    options: &[&str],
) -> (serde_json::Value, Vec<usize>, Vec<u8>) {
    let out = out_dir(name);
    std::fs::create_dir_all(&out).expect("output directory");
    let mat = out.join("mat.bin");
    let view = format!("binary:{}", mat.display());
    let mut opts = options.to_vec();
    opts.extend_from_slice(&["-ksp_view_mat", &view]);
    let events = ["FpJacobian", "FpSlotSearch", "MatSetPreallCOO"];
    let (s, counts) = run_with_events(ranks, case, &out, sets, &opts, &events);
    let bytes = std::fs::read(&mat).expect("the operators were written");
    (s, counts, bytes)
}

/// Every error and quantity of interest, the Newton and Krylov counts per step: bitwise equal.
fn assert_bitwise_same_run(a: &serde_json::Value, b: &serde_json::Value, what: &str) {
    let mut compared = 0;
    for key in ["newton_per_step", "krylov_per_step"] {
        assert_eq!(a[key], b[key], "{what}: {key}");
    }
    for group in ["errors", "qoi"] {
        let Some(m) = a[group].as_object() else {
            continue;
        };
        for (k, va) in m {
            if let Some(x) = va.as_f64() {
                let y = b[group][k].as_f64().unwrap_or(f64::NAN);
                assert!(
                    x.to_bits() == y.to_bits(),
                    "{what}: {group}.{k} {x} against {y}"
                );
                compared += 1;
            }
        }
    }
    assert!(compared > 5, "{what}: only {compared} numbers compared");
}

const FOUR_FRACTURES: [&str; 3] = ["mesh.size=0.3", "time.end=250", "time.output_times=[250.0]"];

/// The default (direct) reproduces `MatSetValues` byte for byte: operators and runs, with one
/// position search per run, no COO, on 1 and 2 ranks (the four-fractures scene also has the
/// fixed-stress matrix and, on 2 ranks, rows assembled by the other rank).
#[test]
fn direct_assembly_reproduces_the_set_values_runs_byte_for_byte() {
    let cases: [(&str, &str, &[&str]); 3] = [
        (
            "cases/four-fractures-conductive.toml",
            "ff",
            &FOUR_FRACTURES,
        ),
        ("cases/cubic-law-injection.toml", "cubic", &[]),
        ("cases/terzaghi.toml", "terz", &[]),
    ];
    for ranks in [1, 2] {
        for (case, tag, sets) in cases {
            if ranks == 2 && tag == "terz" {
                continue; // one column: the 2-rank paths are in "ff" and "cubic"
            }
            let sv = run_case(
                ranks,
                case,
                &format!("direct_{tag}_{ranks}_sv"),
                sets,
                &["-fp_assembly_setvalues"],
            );
            let d = run_case(ranks, case, &format!("direct_{tag}_{ranks}"), sets, &[]);
            println!(
                "{case} on {ranks} rank(s): FpJacobian, FpSlotSearch, MatSetPreallCOO = {:?} \
                 (MatSetValues), {:?} (direct); {} bytes of operators",
                sv.1,
                d.1,
                d.2.len()
            );
            assert!(d.1[0] >= 3, "{case}: at least three assemblies: {:?}", d.1);
            assert_eq!(
                sv.1[1..],
                [0, 0],
                "{case}: no search, no COO with MatSetValues"
            );
            assert_eq!(
                d.1,
                [sv.1[0], 1, 0],
                "{case}: one search, no COO, by default"
            );
            assert!(
                d.2 == sv.2,
                "{case} on {ranks} rank(s): the operators differ"
            );
            assert_bitwise_same_run(&sv.0, &d.0, &format!("{case} on {ranks} rank(s)"));
        }
    }
}

/// The search at every assembly (what a changed pattern triggers) gives the same operators and run.
#[test]
fn searching_at_every_assembly_gives_the_same_run() {
    for ranks in [1, 2] {
        let case = "cases/four-fractures-conductive.toml";
        let once = run_case(
            ranks,
            case,
            &format!("direct_once_{ranks}"),
            &FOUR_FRACTURES,
            &[],
        );
        let every = run_case(
            ranks,
            case,
            &format!("direct_every_{ranks}"),
            &FOUR_FRACTURES,
            &["-fp_assembly_direct_search"],
        );
        println!(
            "{ranks} rank(s): {:?} once, {:?} every time",
            once.1, every.1
        );
        assert_eq!(every.1[0], once.1[0], "same assemblies");
        assert_eq!(
            every.1[1],
            every.1[0] - 1,
            "a search at every assembly but the first"
        );
        assert!(every.2 == once.2, "the operators differ");
        assert_bitwise_same_run(
            &once.0,
            &every.0,
            &format!("search every time, {ranks} rank(s)"),
        );
    }
}
