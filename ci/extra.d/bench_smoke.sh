#!/usr/bin/env bash
# The benchmark harness runs once, briefly, on small frames: it must work
# (clippy already compiled every bench), and OpenCV's component count on
# the kernel's own score image must equal the kernel's (the harness exits
# non-zero otherwise). No time is judged here: speed claims are benchmark
# outputs (benches/PERFORMANCE.md), never assertions.
set -euo pipefail
cd "$(dirname "$0")/../.."
# Under ci/test.sh, the binary its tests built (LASERLINE_COMPARE_BIN): a
# `cargo run` of the benches alone resolves other features and compiles
# their dependencies again.
if [ -n "${LASERLINE_COMPARE_BIN:-}" ]; then
  compare=("$LASERLINE_COMPARE_BIN")
else
  compare=(cargo run -q -p laserline-benches --bin laserline-compare --)
fi
"${compare[@]}" --sizes 320x240,640x480 --frames 2 --passes 1
