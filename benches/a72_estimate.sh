#!/usr/bin/env bash
# Estimates the kernel's time per frame on one Cortex-A72 core (Raspberry Pi
# 4, 1.5 GHz) without one (../shared/DESIGN.md §5):
#  1. builds the probe for aarch64-unknown-linux-gnu,
#  2. writes simulated frames (benches' generator) as raw bytes,
#  3. runs the probe under qemu-aarch64 with -singlestep -d nochain,exec:
#     one log line per executed guest instruction (counted through a FIFO,
#     nothing is written to disk), for K and 2K kernel passes; the
#     difference is K passes with start-up and file reading cancelled,
#  4. checks the emulated checksum equals the native one (same results),
#  5. feeds the hottest loop to llvm-mca -mcpu=cortex-a72 for its IPC,
#  6. prints instructions per frame and ms per frame for an IPC range.
# Needs: rustup target aarch64-unknown-linux-gnu, gcc-aarch64-linux-gnu,
# qemu-user, llvm (llvm-mca). Usage:
#   benches/a72_estimate.sh [WxH] [rgb24|yuyv] [line|noise] [STRIPE_A STRIPE_B]
# Environment: K (default 2), FRAMES (default 4), IPC_LO/IPC_HI (0.8/1.6),
# GHZ (1.5).
set -euo pipefail
cd "$(dirname "$0")/.."
SIZE=${1:-640x480}
FORMAT=${2:-rgb24}
SCENE=${3:-line}
SA=${4:-0.70}
SB=${5:-0.90}
K=${K:-2}
FRAMES=${FRAMES:-4}
IPC_LO=${IPC_LO:-0.8}
IPC_HI=${IPC_HI:-1.6}
GHZ=${GHZ:-1.5}
W=${SIZE%x*}
H=${SIZE#*x}
TARGET=aarch64-unknown-linux-gnu
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=${CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER:-aarch64-linux-gnu-gcc}
for tool in qemu-aarch64 aarch64-linux-gnu-gcc; do
  command -v "$tool" >/dev/null || { echo "a72_estimate: $tool missing (apt-get install qemu-user gcc-aarch64-linux-gnu)" >&2; exit 2; }
done
MCA=$(command -v llvm-mca || command -v llvm-mca-19 || command -v llvm-mca-16 || command -v llvm-mca-14 || true)

cargo build -q --release -p laserline-benches --bin laserline-frames
cargo build -q --release --target "$TARGET" -p laserline-benches --bin laserline-a72-probe
PROBE=target/$TARGET/release/laserline-a72-probe
TMP=$(mktemp -d)
trap '[ -n "${KEEP:-}" ] && echo "kept $TMP" >&2 || rm -rf "$TMP"' EXIT
target/release/laserline-frames --out "$TMP/f" --size "$SIZE" --count "$FRAMES" \
  --scene "$SCENE" --stripe "$SA:$SB" --raw
EXT=$FORMAT; [ "$FORMAT" = rgb24 ] && EXT=rgb
FILES=("$TMP"/f/*."$EXT")
THR=()
# The automatic threshold rises above salt-and-pepper noise; fix it so that
# the noise is labelled (the worst case).
[ "$SCENE" = noise ] && THR=(--threshold 60)

count() { # count K -> executed guest instructions
  local fifo=$TMP/trace.$1
  mkfifo "$fifo"
  wc -l <"$fifo" >"$TMP/n.$1" &
  local wcpid=$!
  qemu-aarch64 -L /usr/aarch64-linux-gnu -singlestep -d nochain,exec -D "$fifo" \
    "$PROBE" "${THR[@]}" "$1" "$W" "$H" "$FORMAT" "$SA" "$SB" "${FILES[@]}" >"$TMP/out.$1"
  wait "$wcpid"
  cat "$TMP/n.$1"
}

NATIVE=$(qemu-aarch64 -L /usr/aarch64-linux-gnu "$PROBE" "${THR[@]}" "$K" "$W" "$H" "$FORMAT" "$SA" "$SB" "${FILES[@]}")
N1=$(count "$K")
N2=$(count $((2 * K)))
[ "$(cat "$TMP/out.$K")" = "$NATIVE" ] || { echo "a72_estimate: checksum differs under tracing" >&2; exit 1; }
NATIVE_X86=$(cargo run -q --release -p laserline-benches --bin laserline-a72-probe -- "${THR[@]}" "$K" "$W" "$H" "$FORMAT" "$SA" "$SB" "${FILES[@]}")
[ "$NATIVE_X86" = "$NATIVE" ] || { echo "a72_estimate: aarch64 result $NATIVE differs from x86-64 $NATIVE_X86" >&2; exit 1; }
PER_FRAME=$(( (N2 - N1) / (K * FRAMES) ))

MCA_IPC=""
if [ -n "$MCA" ]; then
  # The hottest loop of the typical case: the RGB24/YUYV scoring block.
  aarch64-linux-gnu-objdump -d --no-show-raw-insn "$PROBE" >"$TMP/probe.s"
  SYM=$(grep -oE '^[0-9a-f]+ <[^>]*score_row[^>]*>:' "$TMP/probe.s" | head -1 | sed 's/^[0-9a-f]* <\(.*\)>:/\1/')
  awk -v s="<$SYM>:" '$2==s{p=1;next} p&&/^$/{exit} p' "$TMP/probe.s" >"$TMP/fn.s"
  # The first loop with an ld3 (RGB24) or ld4 (YUYV): from its label to the
  # backward branch.
  python3 - "$TMP/fn.s" "$TMP/loop.s" "$FORMAT" <<'PY'
import re, sys
lines = [l for l in open(sys.argv[1]) if re.match(r'\s*[0-9a-f]+:', l)]
ins = []
for l in lines:
    addr, rest = l.split(':', 1)
    ins.append((int(addr, 16), rest.strip()))
key = 'ld3' if sys.argv[3] == 'rgb24' else 'ld4'
best = None
for i, (a, t) in enumerate(ins):
    m = re.match(r'(b\.\w+|b|cbnz|cbz|tbnz|tbz)\s.*?([0-9a-f]+) <', t)
    if m:
        target = int(m.group(2), 16)
        if target < a:
            body = [x for x in ins if target <= x[0] <= a]
            if any(x[1].startswith(key) for x in body):
                best = body
                break
out = open(sys.argv[2], 'w')
if best:
    for _, t in best:
        t = re.sub(r'\s+//.*$', '', t)
        t = re.sub(r'\s*<[^>]*>', '', t)
        # branch targets are not needed by llvm-mca: drop the final branch
        if re.match(r'(b\.\w+|b|cbnz|cbz|tbnz|tbz)\s', t):
            continue
        out.write(t + '\n')
PY
  if [ -s "$TMP/loop.s" ]; then
    "$MCA" -mtriple=aarch64 -mcpu=cortex-a72 -iterations=200 "$TMP/loop.s" >"$TMP/mca.txt" 2>/dev/null || true
    MCA_IPC=$(awk '/^IPC:/{print $2}' "$TMP/mca.txt")
    LOOP_N=$(wc -l <"$TMP/loop.s")
    LOOP_CYC=$(awk '/^Block RThroughput:/{print $3}' "$TMP/mca.txt")
  fi
fi
python3 - "$PER_FRAME" "$IPC_LO" "$IPC_HI" "$GHZ" "${MCA_IPC:-}" "${LOOP_N:-}" "${LOOP_CYC:-}" "$SIZE" "$FORMAT" "$SCENE" "$SA" "$SB" "$N1" "$N2" "$K" "$FRAMES" <<'PY'
import json, sys
n, lo, hi, ghz = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
mca = float(sys.argv[5]) if sys.argv[5] else None
ms = lambda ipc: n / ipc / (ghz * 1e9) * 1e3
print(json.dumps({
    "size": sys.argv[8], "format": sys.argv[9], "scene": sys.argv[10],
    "stripe": [float(sys.argv[11]), float(sys.argv[12])],
    "insns_K": int(sys.argv[13]), "insns_2K": int(sys.argv[14]), "K": int(sys.argv[15]), "frames": int(sys.argv[16]),
    "aarch64_insns_per_frame": n,
    "ipc_range": [lo, hi], "ghz": ghz,
    "a72_ms_per_frame": [round(ms(hi), 4), round(ms(lo), 4)],
    "mca_hot_loop": {"insns": int(sys.argv[6]) if sys.argv[6] else None,
                     "block_rthroughput_cycles": float(sys.argv[7]) if sys.argv[7] else None,
                     "ipc": mca},
    "a72_ms_if_all_ran_at_hot_loop_ipc": round(ms(mca), 4) if mca else None,
}))
PY
