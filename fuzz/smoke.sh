#!/usr/bin/env bash
# Runs every fuzz target for N seconds (default 30) from its checked-in seed
# corpus and prints how many executions each ran. Exit status 1 if any target
# failed (crash, panic, timeout, out of memory): the input is left in
# fuzz/artifacts/<target>/ and its path and bytes (base64) are printed, so a
# CI log alone is enough to reproduce it. Exit status 2 if the fuzzers could
# not be built.
#
#   bash fuzz/smoke.sh [SECONDS]
#
# New inputs the fuzzer finds go to a scratch folder, never into corpus/.
#
# Toolchain: cargo-fuzz needs nightly-only compiler flags (-Zsanitizer).
# A rustup `nightly` is used when there is one; otherwise (CI has only
# stable, and cannot fetch a nightly) the default toolchain with
# RUSTC_BOOTSTRAP=1, which allows the same flags on a stable compiler; the
# sanitizer runtimes ship with stable's rust-std too, so the build is the
# same. cargo-fuzz is installed when missing (`cargo install`, ~1-2 min).
#
#   FUZZ_TOOLCHAIN=stable|nightly|<rustup toolchain>  force a toolchain
#   FUZZ_SANITIZER=address|none|...   cargo fuzz -s (default address)
#   FUZZ_JOBS=N   targets run at once (default: the number of cores; each
#                 libFuzzer process uses one, so each target gets the same
#                 time on a core as it would alone, and the run takes
#                 SECONDS per core's share of the targets, not per target)
#   FUZZ_SEED=N   libFuzzer's -seed (default 1). A fixed seed makes the run
#                 a prefix of the same mutation sequence: a CI machine that
#                 runs fewer executions than a clean local run cannot find
#                 what the local run did not. FUZZ_SEED=0 draws a new seed
#                 (deeper exploration, for a run that does not gate).
set -uo pipefail
secs="${1:-30}"
cd "$(dirname "$0")"

toolchain=${FUZZ_TOOLCHAIN:-}
if [ -z "$toolchain" ] && rustup toolchain list 2>/dev/null | grep -q '^nightly-'; then
    toolchain=nightly
fi
cargo=(cargo ${toolchain:+"+$toolchain"})
rustc_version=$(rustc ${toolchain:+"+$toolchain"} -V) || exit 2
case $rustc_version in
    *nightly*) ;;
    *) export RUSTC_BOOTSTRAP=1 ;;
esac
sanitizer=${FUZZ_SANITIZER:-address}
echo "smoke: $rustc_version${RUSTC_BOOTSTRAP:+ (RUSTC_BOOTSTRAP=1)}, sanitizer $sanitizer, ${secs}s per target" >&2

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "smoke: installing cargo-fuzz" >&2
    cargo install cargo-fuzz --locked || exit 2
fi

targets=$("${cargo[@]}" fuzz list) || exit 2
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
start=$SECONDS
if ! "${cargo[@]}" fuzz build -s "$sanitizer" >"$scratch/build.log" 2>&1; then
    tail -60 "$scratch/build.log" >&2
    exit 2
fi
echo "smoke: built in $((SECONDS - start)) s" >&2
jobs=${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 1)}
# One target: its run's exit status goes to $scratch/$t.rc.
fuzz_one() {
    local t=$1
    mkdir -p "$scratch/$t" "corpus/$t"
    # -rss_limit_mb: the kernel never allocates; the app's image decoding is
    # bounded at 512 MiB per frame. -timeout: one input takes microseconds,
    # so 30 s is a hang (the robot's watchdog would fire), not a slow machine.
    "${cargo[@]}" fuzz run -s "$sanitizer" "$t" "$scratch/$t" "corpus/$t" -- \
        -max_total_time="$secs" -timeout=30 -rss_limit_mb=2048 -seed="${FUZZ_SEED:-1}" \
        -print_final_stats=1 >"$scratch/$t.log" 2>&1
    echo $? >"$scratch/$t.rc"
}
for t in $targets; do
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
    fuzz_one "$t" &
done
wait
failed=0
printf '%-22s %10s %8s  %s\n' target executions exec/s result
for t in $targets; do
    log="$scratch/$t.log"
    rc=$(cat "$scratch/$t.rc" 2>/dev/null || echo "?")
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    if [ "$rc" = 0 ]; then
        printf '%-22s %10s %8s  %s\n' "$t" "${execs:-?}" "${rate:-?}" clean
        continue
    fi
    failed=1
    printf '%-22s %10s %8s  %s\n' "$t" "${execs:-?}" "${rate:-?}" "FAILED (rc $rc)"
    # What went wrong: from the first report line to the end, bounded.
    awk '/panicked at|==[0-9]*==ERROR|ERROR: libFuzzer|ALARM: working|deadly signal/ {on=1} on' "$log" |
        head -60 >&2
    input=$(sed -n 's/.*Test unit written to //p' "$log" | tail -1)
    if [ -n "$input" ] && [ -f "$input" ]; then
        echo "smoke: $t: failing input: $input" >&2
        echo "smoke: reproduce: (cd fuzz && ${RUSTC_BOOTSTRAP:+RUSTC_BOOTSTRAP=1 }${cargo[*]} fuzz run -s $sanitizer $t $input)" >&2
        if [ "$(wc -c <"$input")" -le 65536 ]; then
            echo "smoke: its bytes (base64 -d > input):" >&2
            base64 -w 76 "$input" >&2
        fi
    else
        echo "smoke: $t: no failing input was written; the run's log:" >&2
        tail -40 "$log" >&2
    fi
done
exit "$failed"
