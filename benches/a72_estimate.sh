#!/usr/bin/env bash
# Estimates the kernel's time per frame on one Cortex-A72 core (Raspberry Pi
# 4, 1.5 GHz) without one. Method (../shared/DESIGN.md §5; details and every
# assumption in benches/a72_model.py and benches/PERFORMANCE.md):
#  1. builds the probe (laserline-a72-probe: the kernel alone, K passes over
#     raw frames) for aarch64-unknown-linux-gnu,
#  2. writes simulated frames (the criterion benches' generator) as raw bytes,
#  3. checks the probe's result checksum under qemu equals the x86-64 one,
#  4. runs it under `qemu-aarch64 -cpu cortex-a72` (so glibc picks the
#     routines it would pick on an A72) with `-singlestep -d nochain,exec`:
#     one trace line per executed guest instruction, counted per PC through
#     a FIFO (nothing stored), for K and 2K passes; the difference is K
#     passes with start-up, file reading and priming cancelled,
#  5. a72_model.py: instructions per frame, the hottest innermost loops
#     through llvm-mca -mcpu=cortex-a72, the rest at an assumed IPC range,
#     plus the time to stream the stripe from DRAM at an assumed bandwidth.
# Wall time under qemu means nothing and is not used.
# Needs: rustup target aarch64-unknown-linux-gnu, gcc-aarch64-linux-gnu,
# libc6-dev-arm64-cross, qemu-user, llvm (llvm-mca). Usage:
#   benches/a72_estimate.sh [WxH] [rgb24|yuyv] [line|noise] [STRIPE_A STRIPE_B]
# Environment: K (default 2), FRAMES (default 4), GHZ (1.5), IPC_REST
# (0.5:1.2), DRAM_GBPS (2:5), KEEP=1 keeps the work folder, RAW_DIR=DIR
# uses DIR/*.rgb or DIR/*.yuyv (headerless frames of WxH) instead of
# simulated ones (the scene argument then only names the run), PLAIN=1
# turns the kernel's smoothing and ridge scores off (default: on, as the app),
# DECIDE=1 adds the steering decision after the kernel on every frame
# (without a calibrated floor): the decision's cost is the difference.
set -euo pipefail
cd "$(dirname "$0")/.."
SIZE=${1:-640x480}
FORMAT=${2:-rgb24}
SCENE=${3:-line}
SA=${4:-0.70}
SB=${5:-0.90}
K=${K:-2}
FRAMES=${FRAMES:-4}
W=${SIZE%x*}
H=${SIZE#*x}
TARGET=aarch64-unknown-linux-gnu
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=${CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER:-aarch64-linux-gnu-gcc}
for tool in qemu-aarch64 aarch64-linux-gnu-gcc aarch64-linux-gnu-objdump python3; do
  command -v "$tool" >/dev/null || { echo "a72_estimate: $tool missing (apt-get install qemu-user gcc-aarch64-linux-gnu libc6-dev-arm64-cross)" >&2; exit 2; }
done
MCA=$(command -v llvm-mca || command -v llvm-mca-19 || command -v llvm-mca-16 || command -v llvm-mca-14 || true)
[ -n "$MCA" ] || { echo "a72_estimate: llvm-mca missing (apt-get install llvm)" >&2; exit 2; }

cargo build -q --release -p laserline-benches --bin laserline-frames --bin laserline-a72-probe
cargo build -q --release --target "$TARGET" -p laserline-benches --bin laserline-a72-probe
PROBE=target/$TARGET/release/laserline-a72-probe
TMP=$(mktemp -d)
trap '[ -n "${KEEP:-}" ] && echo "kept $TMP" >&2 || rm -rf "$TMP"' EXIT
EXT=$FORMAT; [ "$FORMAT" = rgb24 ] && EXT=rgb
if [ -n "${RAW_DIR:-}" ]; then
  # Your own frames: headerless WxH files named *.rgb or *.yuyv.
  FILES=("$RAW_DIR"/*."$EXT")
  FRAMES=${#FILES[@]}
else
  target/release/laserline-frames --out "$TMP/f" --size "$SIZE" --count "$FRAMES" \
    --scene "$SCENE" --stripe "$SA:$SB" --raw
  FILES=("$TMP"/f/*."$EXT")
fi
THR=()
# The automatic threshold rises above salt-and-pepper noise; fix it so that
# the noise is labelled (the worst case).
[ "$SCENE" = noise ] && THR=(--threshold 60)
# PLAIN=1: no smoothing or ridge scores (the work the peers do).
[ -n "${PLAIN:-}" ] && THR+=(--plain)
# DECIDE=1: the steering decision on each frame's line profile too.
[ -n "${DECIDE:-}" ] && THR+=(--decide)
QEMU=(qemu-aarch64 -cpu cortex-a72 -L /usr/aarch64-linux-gnu)
ARGS=("$W" "$H" "$FORMAT" "$SA" "$SB" "${FILES[@]}")

# count_pcs, stripe_rows and row_bytes.
. benches/trace_lib.sh
count() { # K -> $TMP/counts.K, the probe's output in $TMP/out.K
  count_pcs "$TMP/counts.$1" "$TMP/out.$1" "${QEMU[@]}" "$PROBE" "${THR[@]}" "$1" "${ARGS[@]}"
}

EMU=$("${QEMU[@]}" "$PROBE" "${THR[@]}" "$K" "${ARGS[@]}")
NATIVE=$(target/release/laserline-a72-probe "${THR[@]}" "$K" "${ARGS[@]}")
[ "$EMU" = "$NATIVE" ] || { echo "a72_estimate: aarch64 result $EMU differs from x86-64 $NATIVE" >&2; exit 1; }
count "$K"
count $((2 * K))
ROWS=$(stripe_rows "$H" "$SA" "$SB")
[ "$(cat "$TMP/out.$K")" = "$NATIVE" ] || { echo "a72_estimate: checksum differs under tracing" >&2; exit 1; }
python3 benches/a72_model.py --binary "$PROBE" --counts-k "$TMP/counts.$K" \
  --counts-2k "$TMP/counts.$((2 * K))" --k "$K" --frames "$FRAMES" \
  --stripe-bytes $((ROWS * $(row_bytes "$W" "$FORMAT"))) --mca "$MCA" --ghz "${GHZ:-1.5}" \
  --ipc-rest "${IPC_REST:-0.5:1.2}" --dram-gbps "${DRAM_GBPS:-2:5}" |
  python3 -c "import json,sys; d=json.load(sys.stdin); d.update(size='$SIZE', format='$FORMAT', scene='$SCENE', raw_dir='${RAW_DIR:-}', plain=bool('${PLAIN:-}'), decide=bool('${DECIDE:-}'), stripe=[$SA,$SB], stripe_rows=$ROWS, frames=$FRAMES, k=$K); print(json.dumps(d, indent=1))"
