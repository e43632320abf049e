#!/usr/bin/env bash
# Run every fuzz target for a bounded time, one after the other (not part of CI).
#
#   fuzz/run.sh [SECONDS]     # default 60 s per target
#
# Installs cargo-fuzz (crates.io, into ~/.cargo/bin) if it is missing, builds all targets once
# with AddressSanitizer (FUZZ_SANITIZER=none to build without), seeds each corpus from the
# shipped arms and scenarios, runs each target for SECONDS, and prints one row per target:
# executions, seconds, corpus size, findings (crash/timeout/oom files written this run, under
# fuzz/artifacts/TARGET/). Exits 1 if any target found something.
#
# No nightly toolchain is needed: RUSTC_BOOTSTRAP=1 lets the stable toolchain accept the
# unstable flags cargo-fuzz passes (-Zsanitizer=address and the sancov passes).
set -euo pipefail

secs=${1:-60}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(dirname "$here")
cd "$here"
export RUSTC_BOOTSTRAP=1
export CARGO_TARGET_DIR=${FUZZ_TARGET_DIR:-$here/target}
sanitizer=${FUZZ_SANITIZER:-address}
# cargo-fuzz forces one codegen unit in release builds unless told otherwise (RUSTFLAGS, so a
# profile setting cannot change it); 16 parallelizes the host-sim tree's codegen
# (docs/results.md, "Fuzzing"). Same flags for build and run, or `cargo fuzz run` rebuilds.
flags=(--fuzz-dir "$here" --sanitizer "$sanitizer" --codegen-units "${FUZZ_CODEGEN_UNITS:-16}")
cargo_fuzz_version=0.13.1

if ! cargo fuzz --version 2>/dev/null | grep -q "$cargo_fuzz_version"; then
    cargo install cargo-fuzz --version "$cargo_fuzz_version" --locked
fi
for deb in libopenblas-dev; do
    dpkg -s "$deb" >/dev/null 2>&1 || { apt-get update && apt-get install -y "$deb"; }
done

start=$(date +%s)
cargo fuzz build "${flags[@]}"
echo "build: $(($(date +%s) - start)) s (sanitizer: $sanitizer)" >&2

# Seeds. Text targets: the shipped files (drives_toml's first byte picks the URDF it is read
# against, in plant::load::SHIPPED_ARMS order). Binary targets: a mode byte that starts from a
# shipped configuration (fuzz/src/lib.rs, SEED_SCENARIOS), or a few valid frames.
seed() {
    local t=$1
    mkdir -p "corpus/$t"
    case $t in
    drives_toml)
        local k=0
        for a in spong1 planar2 rrr3 ypr3 puma6 ur5; do
            { printf "\\x$(printf %02x $k)"; cat "$repo/host-sim/arms/$a/drives.toml"; } >"corpus/$t/$a"
            k=$((k + 1))
        done
        ;;
    scenario) cp "$repo"/host-sim/scenarios/*.toml "corpus/$t/" ;;
    urdf) for a in "$repo"/host-sim/arms/*/; do cp "$a/arm.urdf" "corpus/$t/$(basename "$a").urdf"; done ;;
    config_blob) for k in 0 1 2 3; do printf "\\x02\\x0${k}\\x00\\x00" >"corpus/$t/seed$k"; done ;;
    pil_records | fwc_init)
        for k in 0 1 2 3; do
            { printf "\\x01\\x0${k}\\x00\\x00\\x00"; head -c 168 /dev/zero; } >"corpus/$t/seed$k"
        done
        ;;
    link_frames)
        # Mode 1 reseals the CRCs: Stop, a 1-joint Tick, a Rejected (class 3), garbage, Ready.
        {
            printf '\x01\xa5\x5aS\x00\x00\x00\x00\x00\x00'
            printf '\xa5\x5aT\x18\x00'; head -c 24 /dev/zero; printf '\x00\x00\x00\x00'
            printf '\xa5\x5aN\x14\x00\x03\x02'; head -c 18 /dev/zero; printf '\x00\x00\x00\x00'
            printf '\x13\xa5\xa5\x5aR\x02\x00\x01\x03\x00\x00\x00\x00'
        } >"corpus/$t/frames"
        ;;
    esac
}

max_len() {
    case $1 in drives_toml | scenario | urdf) echo 65536 ;; *) echo 8192 ;; esac
}

rows=()
found=0
for t in $(cargo fuzz list --fuzz-dir "$here"); do
    seed "$t"
    mkdir -p "artifacts/$t"
    before=$(ls "artifacts/$t" | sort)
    log="artifacts/$t.log"
    t0=$(date +%s)
    set +e
    cargo fuzz run "${flags[@]}" "$t" "$here/corpus/$t" -- \
        -max_total_time="$secs" -timeout=10 -rss_limit_mb=4096 -max_len="$(max_len "$t")" \
        -print_final_stats=1 >"$log" 2>&1
    rc=$?
    set -e
    elapsed=$(($(date +%s) - t0))
    execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    corpus=$(find "corpus/$t" -type f | wc -l)
    what=$(comm -13 <(echo "$before") <(ls "artifacts/$t" | sort) | tr '\n' ' ')
    if [ -n "$what" ] || [ "$rc" -ne 0 ]; then
        found=1
        what="${what:-exit $rc }(fuzz/$log)"
    else
        what=none
    fi
    rows+=("| $t | $elapsed | ${execs:-?} | $corpus | $what |")
    echo "${rows[-1]}" >&2
done

echo
echo "| target | seconds | executions | corpus | findings |"
echo "|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
exit "$found"
