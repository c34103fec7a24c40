#!/bin/sh
# Regenerates src/petsc/known_options.txt: the PETSc option names that `-help` lists in runs of
# shipped cases with the default and the alternative recipes (the names the run's objects queried),
# and fracporo's own -fp_ options (from the sources).
# Usage, from the repository root after `cargo build --release`: sh scripts/known-options.sh
set -e
BIN=${BIN:-target/release/fracporo}
OUT=src/petsc/known_options.txt
TMP=$(mktemp -d)
run() { "$BIN" run "$@" --out "$TMP/out" -skip_petscrc -help >> "$TMP/help" 2>&1 || true; }
run cases/elastic-mms.toml
for r in mechanics-direct mechanics-amg-rbm mechanics-sa; do run cases/elastic-mms.toml -options_file petsc-options/$r.opts; done
run cases/flow-hydrostatic.toml
run cases/fracture-barrier-flow.toml
run cases/poro-mms.toml --set time.steps=1
for r in poro-direct poro-schur poro-fieldsplit-ilu poro-fieldsplit-2v poro-fieldsplit-frame; do
  run cases/poro-mms.toml --set time.steps=1 -options_file petsc-options/$r.opts
done
run cases/four-fractures-conductive.toml --set time.end=100 --set 'time.output_times=[100]'
run cases/sneddon.toml
{
  echo "# PETSc options listed by -help in runs of the shipped cases and recipes, and fracporo's -fp_ options (scripts/known-options.sh)."
  { grep -o '^ *-[A-Za-z][A-Za-z0-9_]*' "$TMP/help" | tr -d ' '; grep -rhoE '"-fp_[a-z0-9_]+' src | tr -d '"'; } | sort -u
} > "$OUT"
rm -rf "$TMP"
wc -l "$OUT"
