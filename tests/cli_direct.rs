//! Direct Jacobian assembly into PETSc's storage (`solver::direct`, the default for AIJ matrices)
//! against the `MatSetValues` path (`-fp_assembly_setvalues`): the operators of every solve are
//! the same (`-ksp_view_mat binary`) byte for byte but for the sign of zero values, and the runs
//! are bitwise the same, on 1 and 2 ranks, for a linear coupled scene with split-node fractures
//! and the fixed-stress matrix, a nonlinear one (a Jacobian per Newton iteration) and Terzaghi
//! (many step lengths). By default the first assembly builds the pattern from its own sink calls
//! and creates the matrices on it (`FpPattern`, no search); the positions are searched at every
//! assembly with `-fp_assembly_direct_search` (the path a changed pattern takes), or once, at the
//! second assembly, after a first one through `MatSetValues` (`-fp_assembly_first_setvalues`,
//! the way before), with the same run. After the first assembly of a coupled scene without
//! contact, only the flow rows are assembled again (`FpFlowRows`; every row with
//! `-fp_assembly_all_rows`), with the same operators; and the same with a position per column
//! instead of one per column pair (`-fp_assembly_no_pairs`).

mod common;
use common::*;

/// Runs `case` with `sets` and `options`, `-log_view` and the operator of every solve written to
/// `mat.bin` in the output directory; returns the summary, the counts of `FpJacobian`,
/// `FpSlotSearch`, `MatSetPreallCOO`, `FpPattern` and `FpFlowRows`, and the bytes of `mat.bin`.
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
    let events = [
        "FpJacobian",
        "FpSlotSearch",
        "MatSetPreallCOO",
        "FpPattern",
        "FpFlowRows",
    ];
    let (s, counts) = run_with_events(ranks, case, &out, sets, &opts, &events);
    let bytes = std::fs::read(&mat).expect("the operators were written");
    (s, counts, bytes)
}

/// Whether two `-ksp_view_mat binary` files hold the same matrices: the same bytes, except that a
/// value may be +0.0 in one and -0.0 in the other (a first `MatSetValues` into an empty entry
/// stores a -0.0 as it comes; an addition to a stored 0.0 gives +0.0). Each matrix is PETSc's
/// binary layout (big-endian): class id, rows, columns, non-zeros, the row lengths, the columns,
/// the values.
fn same_operators(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let int = |at: usize| i32::from_be_bytes(a[at..at + 4].try_into().expect("4 bytes")) as usize;
    let value =
        |x: &[u8], at: usize| f64::from_be_bytes(x[at..at + 8].try_into().expect("8 bytes"));
    let (mut at, mut matrices) = (0, 0);
    while at < a.len() {
        let (rows, nnz) = (int(at + 4), int(at + 12));
        let values = at + 16 + 4 * (rows + nnz);
        let end = values + 8 * nnz;
        if end > a.len() || a[at..values] != b[at..values] {
            return false;
        }
        let same = (0..nnz).all(|k| {
            let (x, y) = (value(a, values + 8 * k), value(b, values + 8 * k));
            x.to_bits() == y.to_bits() || (x == 0.0 && y == 0.0)
        });
        if !same {
            return false;
        }
        at = end;
        matrices += 1;
    }
    matrices > 0
}

#[test]
fn same_operators_tells_signed_zeros_from_other_differences() {
    // One 1x1 matrix: class id, rows, columns, non-zeros, row length, column, value.
    let mat = |v: f64| -> Vec<u8> {
        let mut b = Vec::new();
        for i in [1211216, 1, 1, 1, 1, 0] {
            b.extend_from_slice(&i32::to_be_bytes(i));
        }
        b.extend_from_slice(&v.to_be_bytes());
        b
    };
    assert!(same_operators(&mat(0.0), &mat(-0.0)));
    assert!(same_operators(&mat(1.5), &mat(1.5)));
    assert!(!same_operators(&mat(1.5), &mat(-1.5)));
    assert!(!same_operators(&mat(0.0), &mat(1e-300)));
    let mut two = mat(1.0);
    two.extend(mat(2.0));
    assert!(!same_operators(&two, &mat(1.0)));
    assert!(!same_operators(&[], &[]), "no matrix at all");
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

/// The default (direct) reproduces `MatSetValues`: operators (but for signed zeros) and runs, with
/// the pattern built once per run and no search, no COO, on 1 and 2 ranks (the four-fractures
/// scene also has the fixed-stress matrix and, on 2 ranks, rows assembled by the other rank;
/// Sneddon is mechanics only, whose Jacobian has block size 2 and a near null space for AMG).
#[test]
fn direct_assembly_reproduces_the_set_values_runs_byte_for_byte() {
    let cases: [(&str, &str, &[&str]); 4] = [
        (
            "cases/four-fractures-conductive.toml",
            "ff",
            &FOUR_FRACTURES,
        ),
        ("cases/cubic-law-injection.toml", "cubic", &[]),
        ("cases/terzaghi.toml", "terz", &[]),
        // Mechanics only: block size 2 and the rigid-body near null space on the new storage.
        ("cases/sneddon.toml", "sneddon", &[]),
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
                "{case} on {ranks} rank(s): FpJacobian, FpSlotSearch, MatSetPreallCOO, FpPattern \
                 = {:?} (MatSetValues), {:?} (direct); {} bytes of operators",
                sv.1,
                d.1,
                d.2.len()
            );
            let least = if tag == "sneddon" { 1 } else { 3 };
            assert!(
                d.1[0] >= least,
                "{case}: at least {least} assemblies: {:?}",
                d.1
            );
            assert_eq!(
                sv.1[1..],
                [0, 0, 0, 0],
                "{case}: no search, no COO, no pattern with MatSetValues"
            );
            // Coupled scenes without contact keep their displacement rows after the first
            // assembly and assemble only the flow rows again; Sneddon has no flow rows.
            let flow_rows = if tag == "sneddon" { 0 } else { sv.1[0] - 1 };
            assert_eq!(
                d.1,
                [sv.1[0], 0, 0, 1, flow_rows],
                "{case}: one pattern, no search, no COO, the flow rows alone after the first, \
                 by default"
            );
            assert!(
                same_operators(&d.2, &sv.2),
                "{case} on {ranks} rank(s): the operators differ"
            );
            assert_bitwise_same_run(&sv.0, &d.0, &format!("{case} on {ranks} rank(s)"));
            if tag == "ff" || tag == "cubic" {
                // Every row at every assembly: the same operators, bitwise.
                let all = run_case(
                    ranks,
                    case,
                    &format!("direct_{tag}_{ranks}_all"),
                    sets,
                    &["-fp_assembly_all_rows"],
                );
                assert_eq!(all.1, [sv.1[0], 0, 0, 1, 0], "{case}: every row");
                assert!(
                    all.2 == d.2,
                    "{case} on {ranks} rank(s): the operators differ with every row"
                );
                assert_bitwise_same_run(&all.0, &d.0, &format!("{case}, every row"));
                // A position per column instead of one per column pair (a node's x and y):
                // the same operators, bitwise.
                let single = run_case(
                    ranks,
                    case,
                    &format!("direct_{tag}_{ranks}_no_pairs"),
                    sets,
                    &["-fp_assembly_no_pairs"],
                );
                assert_eq!(
                    single.1, d.1,
                    "{case}: the same events without column pairs"
                );
                assert!(
                    single.2 == d.2,
                    "{case} on {ranks} rank(s): the operators differ without column pairs"
                );
                assert_bitwise_same_run(&single.0, &d.0, &format!("{case}, no column pairs"));
            }
            if tag == "sneddon" {
                // The way before: the first (here the only) assembly through `MatSetValues` into
                // the preallocation, the same operators as `-fp_assembly_setvalues`, bitwise.
                let first = ["-fp_assembly_first_setvalues"];
                let once = run_case(
                    ranks,
                    case,
                    &format!("direct_{tag}_{ranks}_fsv"),
                    sets,
                    &first,
                );
                assert_eq!(once.1, [sv.1[0], 0, 0, 0, 0], "{case}: no pattern");
                assert!(
                    once.2 == sv.2,
                    "{case} on {ranks} rank(s): the operators differ"
                );
            }
        }
    }
}

/// The search at every assembly (what a changed pattern triggers) gives the same operators and
/// run, and so does a first assembly through `MatSetValues` (and a search at the second).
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
        let first_sv = run_case(
            ranks,
            case,
            &format!("direct_first_sv_{ranks}"),
            &FOUR_FRACTURES,
            &["-fp_assembly_first_setvalues"],
        );
        println!(
            "{ranks} rank(s): {:?} by default, {:?} searching every time, {:?} first through \
             MatSetValues",
            once.1, every.1, first_sv.1
        );
        assert_eq!(every.1[0], once.1[0], "same assemblies");
        assert_eq!(first_sv.1[0], once.1[0], "same assemblies");
        assert_eq!(
            every.1[1..],
            [every.1[0], 0, 1, 0],
            "a search (every row) at every assembly"
        );
        // After the search at the second assembly, the flow rows alone.
        assert_eq!(
            first_sv.1[1..],
            [1, 0, 0, once.1[0] - 2],
            "one search, no pattern"
        );
        assert!(every.2 == once.2, "the operators differ");
        assert!(
            same_operators(&first_sv.2, &once.2),
            "the operators differ with a first assembly through MatSetValues"
        );
        assert_bitwise_same_run(
            &once.0,
            &first_sv.0,
            &format!("first through MatSetValues, {ranks} rank(s)"),
        );
        assert_bitwise_same_run(
            &once.0,
            &every.0,
            &format!("search every time, {ranks} rank(s)"),
        );
    }
}
