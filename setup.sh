#!/usr/bin/env bash
# One-stop set-up for a fresh Debian 12 machine (run as root):
#   bash setup.sh run    install what is missing, build, run the default case on 2 MPI ranks
#   bash setup.sh test   install what is missing, build, run the whole test suite (1- and 2-rank runs)
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(petsc-dev libmetis-dev libhypre-dev libopenmpi-dev openmpi-bin libclang-dev pkg-config)

install_missing() {
    local missing=()
    for p in "${PACKAGES[@]}"; do
        dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
    done
    if [ ${#missing[@]} -gt 0 ]; then
        echo "setup: installing ${missing[*]}"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    fi
    if ! command -v cargo >/dev/null 2>&1; then
        [ -x "$HOME/.cargo/bin/cargo" ] && export PATH="$HOME/.cargo/bin:$PATH"
    fi
    command -v cargo >/dev/null 2>&1 || { echo "setup: cargo (Rust >= 1.80) not found; install Rust first" >&2; exit 1; }
    # A clean build takes about 0.5 GB in target/release, the test suite's outputs 1.2 GB in
    # target/tmp, the crates 0.2 GB in CARGO_HOME. A full disk shows up as the linker dying
    # ("signal 7 [Bus error]"): say so first.
    local free_mb
    free_mb=$(df -Pm . | awk 'NR == 2 { print $4 }')
    if [ -n "$free_mb" ] && [ "$free_mb" -lt 2048 ]; then
        echo "setup: warning: only ${free_mb} MB free on the disk of $(pwd); the build and the test suite need about 2 GB; free some space (old target/ directories) if the linker fails with a bus error" >&2
    fi
}

# mpirun as root (CI, containers) needs these.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1

case "${1:-}" in
    run)
        install_missing
        cargo build --release
        mpirun -n 2 target/release/fracporo run cases/elastic-mms.toml -skip_petscrc
        ;;
    test)
        install_missing
        start=$(date +%s)
        cargo build --release --all-targets
        log=$(mktemp)
        set +e
        cargo test --release --no-fail-fast 2>&1 | tee "$log"
        status=${PIPESTATUS[0]}
        set -e
        passed=$(awk '/^test result:/ { for (i = 1; i < NF; i++) if ($(i+1) ~ /^passed/) s += $i } END { print s + 0 }' "$log")
        failed=$(awk '/^test result:/ { for (i = 1; i < NF; i++) if ($(i+1) ~ /^failed/) s += $i } END { print s + 0 }' "$log")
        rm -f "$log"
        echo "setup: test suite took $(( $(date +%s) - start )) s"
        echo "tests: ${passed:-0} passed, ${failed:-0} failed"
        exit "$status"
        ;;
    *)
        echo "usage: bash setup.sh run|test" >&2
        exit 2
        ;;
esac
