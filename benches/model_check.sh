#!/usr/bin/env bash
# Checks the A72 estimate's method (benches/a72_estimate.sh) on a machine
# that can be timed: this x86-64 one. The same steps, on the x86-64 build of
# the same probe and frames:
#  1. x86-64 instructions per frame, counted per PC under qemu-x86_64
#     (-singlestep -d nochain,exec) for K and 2K passes;
#  2. a72_model.py --arch x86_64: the hottest innermost loops through
#     llvm-mca -mcpu=$MCA_CPU, the rest at the same assumed IPC range as for
#     the A72 (IPC_REST, default 0.5:1.2), cycles to time at the clock
#     laserline-clock measures now (the VM hides the counters and the turbo);
#  3. the probe's own time, natively: best of 9 runs of KT and 3·KT passes,
#     the difference over 2·KT·frames.
# Prints the model's JSON, then one line: predicted compute µs against
# measured µs. Needs qemu-user (qemu-x86_64), llvm (llvm-mca), binutils.
#   benches/model_check.sh [WxH] [rgb24|yuyv] [STRIPE_A STRIPE_B]
# Environment: K (2), KT (300), FRAMES (4), PLAIN=1 (plain scores),
# MCA_CPU (sapphirerapids: this machine reports AMX and AVX512-FP16),
# IPC_REST (0.5:1.2).
set -euo pipefail
cd "$(dirname "$0")/.."
SIZE=${1:-640x480}
FORMAT=${2:-rgb24}
SA=${3:-0.70}
SB=${4:-0.90}
K=${K:-2}
KT=${KT:-300}
FRAMES=${FRAMES:-4}
W=${SIZE%x*}
H=${SIZE#*x}
for tool in qemu-x86_64 objdump readelf python3; do
  command -v "$tool" >/dev/null || { echo "model_check: $tool missing (apt-get install qemu-user binutils)" >&2; exit 2; }
done
MCA=$(command -v llvm-mca || command -v llvm-mca-19 || command -v llvm-mca-16 || command -v llvm-mca-14 || true)
[ -n "$MCA" ] || { echo "model_check: llvm-mca missing (apt-get install llvm)" >&2; exit 2; }
cargo build -q --release -p laserline-benches --bin laserline-frames --bin laserline-a72-probe --bin laserline-clock
PROBE=target/release/laserline-a72-probe
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
target/release/laserline-frames --out "$TMP/f" --size "$SIZE" --count "$FRAMES" \
  --scene line --stripe "$SA:$SB" --raw >/dev/null
EXT=$FORMAT; [ "$FORMAT" = rgb24 ] && EXT=rgb
FILES=("$TMP"/f/*."$EXT")
OPT=(); [ -n "${PLAIN:-}" ] && OPT=(--plain)
ARGS=("$W" "$H" "$FORMAT" "$SA" "$SB" "${FILES[@]}")

# Where qemu loads the (position-independent) probe: its code segment's
# start, less the segment's address in the file.
qemu-x86_64 -d page -D "$TMP/page" "$PROBE" "${OPT[@]}" 1 "${ARGS[@]}" >/dev/null
START=$(awk '/^start_code/ {print $2}' "$TMP/page")
SEG=$(readelf -lW "$PROBE" | awk '$1 == "LOAD" && / R E / {print $3; exit}')
BASE=$(printf '0x%x' $((START - SEG)))
echo "model_check: probe loaded at $BASE" >&2

# count_pcs, stripe_rows and row_bytes, as benches/a72_estimate.sh uses them.
. benches/trace_lib.sh
count() { # K -> $TMP/counts.K, the probe's output in $TMP/out.K
  count_pcs "$TMP/counts.$1" "$TMP/out.$1" qemu-x86_64 "$PROBE" "${OPT[@]}" "$1" "${ARGS[@]}"
}
count "$K"
count $((2 * K))
ROWS=$(stripe_rows "$H" "$SA" "$SB")
NATIVE=$("$PROBE" "${OPT[@]}" "$K" "${ARGS[@]}")
[ "$(cat "$TMP/out.$K")" = "$NATIVE" ] || { echo "model_check: checksum differs under qemu" >&2; exit 1; }

GHZ=$(target/release/laserline-clock)
best() { # passes -> best wall µs of 9 runs
  local b=
  for _ in 1 2 3 4 5 6 7 8 9; do
    local s e
    s=$(date +%s%N)
    "$PROBE" "${OPT[@]}" "$1" "${ARGS[@]}" >/dev/null
    e=$(date +%s%N)
    local d=$(((e - s) / 1000))
    [ -z "$b" ] || [ "$d" -lt "$b" ] && b=$d
  done
  echo "$b"
}
T1=$(best "$KT")
T3=$(best $((3 * KT)))
python3 benches/a72_model.py --arch x86_64 --cpu "${MCA_CPU:-sapphirerapids}" --objdump objdump \
  --base "$BASE" --binary "$PROBE" --counts-k "$TMP/counts.$K" --counts-2k "$TMP/counts.$((2 * K))" \
  --k "$K" --frames "$FRAMES" --stripe-bytes $((ROWS * $(row_bytes "$W" "$FORMAT"))) --mca "$MCA" --ghz "$GHZ" \
  --ipc-rest "${IPC_REST:-0.5:1.2}" >"$TMP/model.json"
cat "$TMP/model.json"
python3 - "$TMP/model.json" "$T1" "$T3" "$KT" "$FRAMES" "$GHZ" <<'EOF'
import json, sys
m = json.load(open(sys.argv[1]))
t1, t3, kt, frames, ghz = (float(x) for x in sys.argv[2:])
measured = (t3 - t1) / (2 * kt * frames)
lo, hi = m['compute_us']
loops = m['loop_cycles_per_frame'] / (ghz * 1e3)
print(f"model_check: clock {ghz:.2f} GHz; predicted compute {lo:.1f}-{hi:.1f} us "
      f"(modelled loops {loops:.1f} us of it); measured {measured:.1f} us "
      f"({measured / lo:.2f}-{measured / hi:.2f} of the prediction)")
EOF
