#!/usr/bin/env bash
# Byte-for-byte comparison of two builds on every shipped case (cases/*.toml, cases/stress/*.toml)
# on 1 and 2 MPI ranks.
#
#   scripts/compare-outputs.sh run BINARY DIR     run every case with BINARY, outputs under DIR
#   scripts/compare-outputs.sh diff DIR_A DIR_B   compare two such trees: every file byte for byte,
#                                                 summary.json with wall times and the build removed
#
# Used to show that a refactoring changed no result (ARCHITECTURE.md, "Moving code").
set -euo pipefail
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
cd "$(dirname "$0")/.."

# summary.json without its wall times (the only key that changes from run to run).
normalize() {
    python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); d.pop("wall_time_s", None); print(json.dumps(d, indent=1, sort_keys=True))' "$1"
}

case "${1:-}" in
run)
    bin=$(realpath "$2"); out=$3
    mkdir -p "$out"
    for c in cases/*.toml cases/stress/*.toml; do
        name=$(echo "${c%.toml}" | tr / _)
        for n in 1 2; do
            d="$out/$name-np$n"
            rm -rf "$d"
            set +e
            timeout 600 mpirun -n "$n" "$bin" run "$c" --out "$d" -skip_petscrc >"$out/$name-np$n.log" 2>&1
            echo "$? $c np$n" >>"$out/status.txt"
            set -e
        done
    done
    ;;
diff)
    a=$2; b=$3; bad=0
    cmp -s "$a/status.txt" "$b/status.txt" || { echo "exit codes differ"; diff "$a/status.txt" "$b/status.txt" || true; bad=1; }
    while IFS= read -r f; do
        rel=${f#"$a"/}
        if [ ! -e "$b/$rel" ]; then echo "only in $a: $rel"; bad=1; continue; fi
        case "$rel" in
        *.log) continue ;;
        *summary.json)
            if ! diff <(normalize "$f") <(normalize "$b/$rel") >/dev/null; then echo "differs: $rel"; bad=1; fi ;;
        *) cmp -s "$f" "$b/$rel" || { echo "differs: $rel"; bad=1; } ;;
        esac
    done < <(find "$a" -type f -not -name status.txt | sort)
    while IFS= read -r f; do
        rel=${f#"$b"/}
        [ -e "$a/$rel" ] || { echo "only in $b: $rel"; bad=1; }
    done < <(find "$b" -type f -not -name status.txt | sort)
    n=$(find "$a" -type f -not -name '*.log' -not -name status.txt | wc -l)
    if [ $bad = 0 ]; then echo "identical: $n files"; else echo "DIFFERENT"; exit 1; fi
    ;;
*) echo "usage: $0 run BINARY DIR | diff DIR_A DIR_B" >&2; exit 2 ;;
esac
