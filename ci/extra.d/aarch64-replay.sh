#!/usr/bin/env bash
# Cross-builds `laserline` for aarch64 (Raspberry Pi 4, 64-bit OS), runs
# `laserline replay` and `calibrate range` under qemu-aarch64, and checks
# that the JSON is the same as the native build's (the timing field
# `kernel_us` removed). Exit status 0 only when every option set gives
# identical lines.
#
# Needs: rustup target aarch64-unknown-linux-gnu, Debian packages
# gcc-aarch64-linux-gnu (linker, set in .cargo/config.toml) and qemu-user
# (qemu-aarch64), and libclang-dev (v4l's bindgen).
#
# Frames: samples/ if it holds any, else a few synthetic frames, plus a
# six of the real photographs (../shared/data/real or $LASERLINE_SHARED)
# when they are there.
#
# The aarch64 build uses the unoptimised `aarch64-ci` profile (Cargo.toml):
# a cold build takes one to two minutes instead of seven, and the results
# must not depend on optimisation anyway. The native side, alone, is the
# release build, so the comparison also checks that optimisation changes
# nothing. Under ci/test.sh it is the binary its end-to-end tests ran
# (LASERLINE_BIN), which costs no build here; its detector is unoptimised
# (generic, compiled in the app at the test build's opt-level 0), so there
# this compares x86-64's paths with aarch64's, and optimisation is checked
# by the kernel's own tests, optimised and at release, against the same
# scalar references as the aarch64 ones. Under qemu an unoptimised JPEG
# decode costs about half a second per 640x480 frame, hence six of them.
#
# Usage: ci/extra.d/aarch64-replay.sh [FRAMES_DIR_OR_FILES...]
#   PROFILE=release ci/extra.d/aarch64-replay.sh    to compare optimised builds
#   NATIVE_PROFILE=dev ...                          native side unoptimised
#   LASERLINE_BIN=FILE ...                          this native binary, unbuilt
set -euo pipefail
cd "$(dirname "$0")/../.."

PROFILE=${PROFILE:-aarch64-ci}
NATIVE_PROFILE=${NATIVE_PROFILE:-release}
dir_of() { case "$1" in dev) echo debug ;; *) echo "$1" ;; esac; }
# TARGET, SYSROOT and the tools' check.
. ci/aarch64.sh

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

# Groups of frames, one replay run each (a replay run takes one frame size):
# the arguments, else samples/ or synthetic frames, and six of the real
# photographs when they are there. Each group is a file of paths.
SHARED=${LASERLINE_SHARED:-../shared}
REAL=$SHARED/data/real
GROUPS_DIR=$WORK/groups
mkdir -p "$GROUPS_DIR"
if [ $# -gt 0 ]; then
    printf '%s\n' "$@" >"$GROUPS_DIR/args"
else
    if [ -d samples ] && find samples -type f \( -name '*.png' -o -name '*.jpg' -o -name '*.ppm' -o -name '*.pgm' \) | grep -q .; then
        echo samples >"$GROUPS_DIR/samples"
    else
        # A line on a textured floor, with a gap and an obstacle step.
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
        echo "$WORK/frames" >"$GROUPS_DIR/synthetic"
    fi
    if [ -d "$REAL/floor-blocks" ]; then
        # Blocked and clear frames of the real drive, in order.
        for n in 0003 0020 0045 0060 0075 0086; do
            echo "$REAL/floor-blocks/img$n.jpg"
        done >"$GROUPS_DIR/real-drive"
    else
        echo "aarch64-replay.sh: no real photographs at $REAL; synthetic frames only" >&2
    fi
fi

if [ -n "${LASERLINE_BIN:-}" ]; then
    NATIVE=$LASERLINE_BIN
    echo "== native: $NATIVE; building $TARGET ($PROFILE)" >&2
else
    echo "== building native ($NATIVE_PROFILE) and $TARGET ($PROFILE)" >&2
    cargo build --profile "$NATIVE_PROFILE" -p laserline
    NATIVE=target/$(dir_of "$NATIVE_PROFILE")/laserline
fi
[ -x "$NATIVE" ] || { echo "aarch64-replay.sh: no native binary $NATIVE" >&2; exit 1; }
cargo build --profile "$PROFILE" -p laserline --target "$TARGET"
CROSS=target/$TARGET/$(dir_of "$PROFILE")/laserline
# ELF e_machine (bytes 18-19) is 0xb7 for aarch64.
[ "$(od -An -tx1 -j18 -N2 "$CROSS" | tr -d ' \n')" = b700 ] ||
    { echo "aarch64-replay.sh: $CROSS is not an aarch64 binary" >&2; exit 1; }

# Option sets: defaults, and ones that take other paths through the kernel.
OPTION_SETS=(
    "--blobs"
    "--blobs --channel red --threshold 60 --connectivity 4"
    "--blobs --stripe 0.40:0.95 --min-area 1 --max-area 0.5"
    "--stripe auto --hysteresis 2 --nearer down"
    "--rule thesis --channel red --threshold 80 --min-area 101 --max-area 0.0999"
)

strip_timing() { sed -E 's/,"kernel_us":[-+0-9.eE]+//; s/"kernel_us":[-+0-9.eE]+,?//'; }

status=0
total=0
for group in "$GROUPS_DIR"/*; do
    mapfile -t INPUTS <"$group"
    g=$(basename "$group")
    for opts in "${OPTION_SETS[@]}"; do
        set +e
        # shellcheck disable=SC2086
        "$NATIVE" replay --quiet $opts "${INPUTS[@]}" >"$WORK/native.raw" 2>"$WORK/native.err"
        rn=$?
        # shellcheck disable=SC2086
        qemu-aarch64 -L "$SYSROOT" "$CROSS" replay --quiet $opts "${INPUTS[@]}" >"$WORK/cross.raw" 2>"$WORK/cross.err"
        rc=$?
        set -e
        strip_timing <"$WORK/native.raw" >"$WORK/native.jsonl"
        strip_timing <"$WORK/cross.raw" >"$WORK/cross.jsonl"
        n=$(wc -l <"$WORK/native.jsonl")
        total=$((total + n))
        if [ "$rn" != "$rc" ]; then
            echo "FAIL [$g $opts]: exit status native $rn, aarch64 $rc" >&2
            cat "$WORK/cross.err" >&2
            status=1
        elif [ "$rn" != 0 ] || [ "$n" -eq 0 ]; then
            echo "FAIL [$g $opts]: exit status $rn, $n JSON lines" >&2
            cat "$WORK/native.err" >&2
            status=1
        elif ! diff -u "$WORK/native.jsonl" "$WORK/cross.jsonl" >"$WORK/diff"; then
            echo "FAIL [$g $opts]: aarch64 JSON differs from native" >&2
            head -40 "$WORK/diff" >&2
            status=1
        else
            echo "ok   [$g $opts]: $n frames, identical JSON" >&2
        fi
    done
done

# The range fit (floating point through libm) and a laser-off pair with the
# fitted model, when the calibration record is there.
PAIRS=$REAL/on-off-pairs
if [ -f "$PAIRS/calibrate.yml" ]; then
    "$NATIVE" calibrate range --readings "$PAIRS/calibrate.yml" >"$WORK/model.json"
    qemu-aarch64 -L "$SYSROOT" "$CROSS" calibrate range --readings "$PAIRS/calibrate.yml" >"$WORK/model.cross.json"
    if diff -u "$WORK/model.json" "$WORK/model.cross.json" >"$WORK/diff"; then
        echo "ok   [calibrate range]: identical fit" >&2
    else
        echo "FAIL [calibrate range]: aarch64 fit differs from native" >&2
        head -20 "$WORK/diff" >&2
        status=1
    fi
    args=(replay --quiet --blobs --range "$WORK/model.json" --scan --laser-off "$PAIRS/sample3-a.jpg" "$PAIRS/sample3-b.jpg")
    "$NATIVE" "${args[@]}" | strip_timing >"$WORK/native.jsonl"
    qemu-aarch64 -L "$SYSROOT" "$CROSS" "${args[@]}" | strip_timing >"$WORK/cross.jsonl"
    if [ -s "$WORK/native.jsonl" ] && diff -u "$WORK/native.jsonl" "$WORK/cross.jsonl" >"$WORK/diff"; then
        echo "ok   [--laser-off --range --scan]: identical JSON" >&2
        total=$((total + 1))
    else
        echo "FAIL [--laser-off --range --scan]: aarch64 JSON differs from native (or none)" >&2
        head -20 "$WORK/diff" >&2
        status=1
    fi
fi
[ $status -eq 0 ] && echo "aarch64 under qemu matches native on $total frame lines" >&2
exit $status
