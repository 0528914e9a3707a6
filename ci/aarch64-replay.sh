#!/usr/bin/env bash
# Cross-builds `laserline` for aarch64 (Raspberry Pi 4, 64-bit OS), runs
# `laserline replay` on the sample frames under qemu-aarch64, and checks that
# the JSON is the same as the native build's (the timing field `kernel_us`
# removed). Exit status 0 only when every option set gives identical lines.
#
# Needs: rustup target aarch64-unknown-linux-gnu, Debian packages
# gcc-aarch64-linux-gnu (linker, set in .cargo/config.toml) and qemu-user
# (qemu-aarch64), and libclang-dev (v4l's bindgen).
#
# Usage: ci/aarch64-replay.sh [FRAMES_DIR_OR_FILES...]   (default: samples/)
#   PROFILE=release ci/aarch64-replay.sh    to compare optimised builds
set -euo pipefail
cd "$(dirname "$0")/.."

PROFILE=${PROFILE:-dev}
case "$PROFILE" in dev) DIR=debug ;; *) DIR=$PROFILE ;; esac
TARGET=aarch64-unknown-linux-gnu
SYSROOT=${QEMU_LD_PREFIX:-/usr/aarch64-linux-gnu}

for tool in aarch64-linux-gnu-gcc qemu-aarch64; do
    command -v "$tool" >/dev/null || {
        echo "ci/aarch64-replay.sh: $tool not found (apt install gcc-aarch64-linux-gnu qemu-user)" >&2
        exit 2
    }
done
rustup target list --installed 2>/dev/null | grep -qx "$TARGET" || rustup target add "$TARGET"

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

INPUTS=("$@")
if [ ${#INPUTS[@]} -eq 0 ]; then
    if [ -d samples ] && find samples -type f \( -name '*.png' -o -name '*.jpg' -o -name '*.ppm' -o -name '*.pgm' \) | grep -q .; then
        INPUTS=(samples)
    else
        # No rendered samples in the repository yet: make a few frames here
        # (a line on a textured floor, with a gap and an obstacle step).
        echo "ci/aarch64-replay.sh: no samples/ frames; generating synthetic ones" >&2
        python3 - "$WORK/frames" <<'PY'
import os, sys
out = sys.argv[1]; os.makedirs(out, exist_ok=True)
w, h = 320, 240
for n in range(6):
    px = bytearray()
    for y in range(h):
        for x in range(w):
            t = (x * 7 + y * 13 + n * 5) % 23
            r, g, b = 90 + t, 85 + t, 80 + t
            row = 190 if (x < 120 or x > 200 or n % 3 == 0) else 175 - n
            if abs(y - row) <= 1 and not (n == 2 and 140 <= x < 170):
                r, g, b = 250, 60 + t, 60
            px += bytes((r, g, b))
    with open(os.path.join(out, f"synthetic{n:02}.ppm"), "wb") as f:
        f.write(b"P6\n%d %d\n255\n" % (w, h) + px)
PY
        INPUTS=("$WORK/frames")
    fi
fi

echo "== building native and $TARGET ($PROFILE)" >&2
cargo build --profile "$PROFILE" -p laserline
cargo build --profile "$PROFILE" -p laserline --target "$TARGET"
NATIVE=target/$DIR/laserline
CROSS=target/$TARGET/$DIR/laserline
# ELF e_machine (bytes 18-19) is 0xb7 for aarch64.
[ "$(od -An -tx1 -j18 -N2 "$CROSS" | tr -d ' \n')" = b700 ] ||
    { echo "ci/aarch64-replay.sh: $CROSS is not an aarch64 binary" >&2; exit 1; }

# Option sets: defaults, and ones that take other paths through the kernel.
OPTION_SETS=(
    "--blobs"
    "--blobs --channel red --threshold 60 --connectivity 4"
    "--blobs --stripe 0.40:0.95 --min-area 1 --max-area 0.5"
)

strip_timing() { sed -E 's/,"kernel_us":[-+0-9.eE]+//; s/"kernel_us":[-+0-9.eE]+,?//'; }

status=0
total=0
for opts in "${OPTION_SETS[@]}"; do
    # shellcheck disable=SC2086
    set +e
    "$NATIVE" replay --quiet $opts "${INPUTS[@]}" >"$WORK/native.raw" 2>"$WORK/native.err"
    rn=$?
    qemu-aarch64 -L "$SYSROOT" "$CROSS" replay --quiet $opts "${INPUTS[@]}" >"$WORK/cross.raw" 2>"$WORK/cross.err"
    rc=$?
    set -e
    strip_timing <"$WORK/native.raw" >"$WORK/native.jsonl"
    strip_timing <"$WORK/cross.raw" >"$WORK/cross.jsonl"
    n=$(wc -l <"$WORK/native.jsonl")
    total=$((total + n))
    if [ "$rn" != "$rc" ]; then
        echo "FAIL [$opts]: exit status native $rn, aarch64 $rc" >&2
        cat "$WORK/cross.err" >&2
        status=1
    elif [ "$n" -eq 0 ]; then
        echo "FAIL [$opts]: no JSON lines" >&2
        cat "$WORK/native.err" >&2
        status=1
    elif ! diff -u "$WORK/native.jsonl" "$WORK/cross.jsonl" >"$WORK/diff"; then
        echo "FAIL [$opts]: aarch64 JSON differs from native" >&2
        head -40 "$WORK/diff" >&2
        status=1
    else
        echo "ok   [$opts]: $n frames, identical JSON (exit $rn)" >&2
    fi
done
[ $status -eq 0 ] && echo "aarch64 under qemu matches native on $total frame lines" >&2
exit $status
