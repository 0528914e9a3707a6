#!/usr/bin/env bash
# Runs every fuzz target for N seconds (default 30) from its checked-in seed
# corpus and prints how many executions each ran. Exit status 1 if any target
# found a crash (the input is left in fuzz/artifacts/<target>/).
#
#   bash fuzz/smoke.sh [SECONDS]
#
# Needs a nightly toolchain and cargo-fuzz (installed here when missing).
# New inputs the fuzzer finds go to a scratch folder, not into corpus/.
set -uo pipefail
secs="${1:-30}"
cd "$(dirname "$0")"

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "smoke: installing cargo-fuzz" >&2
    cargo install cargo-fuzz --locked || exit 2
fi

targets=$(cargo +nightly fuzz list) || exit 2
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
if ! cargo +nightly fuzz build >"$scratch/build.log" 2>&1; then
    tail -60 "$scratch/build.log" >&2
    exit 2
fi
failed=0
printf '%-22s %10s %8s  %s\n' target executions exec/s result
for t in $targets; do
    mkdir -p "$scratch/$t" "corpus/$t"
    log="$scratch/$t.log"
    # -rss_limit_mb: the kernel never allocates; the app's image decoding is
    # bounded at 512 MiB per frame.
    cargo +nightly fuzz run "$t" "$scratch/$t" "corpus/$t" -- \
        -max_total_time="$secs" -rss_limit_mb=2048 -print_final_stats=1 >"$log" 2>&1
    rc=$?
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    if [ "$rc" -eq 0 ]; then
        result=clean
    else
        result="CRASH (rc $rc)"
        failed=1
        grep -m1 -A3 -E 'panicked at|ERROR: (libFuzzer|AddressSanitizer)' "$log" >&2
        grep -m1 'Test unit written to' "$log" >&2
    fi
    printf '%-22s %10s %8s  %s\n' "$t" "${execs:-?}" "${rate:-?}" "$result"
done
exit "$failed"
