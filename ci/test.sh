#!/usr/bin/env bash
# Every test of laserline, from a fresh Debian machine with the Rust
# toolchain: installs what is missing (apt packages, rustup targets, Python
# packages), then runs unit/property/simulator/real-photo tests, the OpenCV
# oracle, no_std builds, clippy, fmt, a benchmark smoke run, a short fuzz
# run, the aarch64 build under qemu and the vivid VM tests (ci/extra.d/).
# Stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
# Each step's wall time, for the summary at the end.
times=()
step() {
  [ -z "${step_name:-}" ] || times+=("$(printf '%5d s  %s' $((SECONDS - step_start)) "$step_name")")
  step_name=$1 step_start=$SECONDS
  printf '\n=== %s (%s)\n' "$1" "$(date +%T)"
}

step "setup"
# Root on CI; elsewhere apt-get goes through sudo.
sudo=()
[ "$(id -u)" = 0 ] || sudo=(sudo)
need_apt=()
# gcc/g++: the host linker and libFuzzer (the fuzz step); libclang-dev: v4l's
# bindgen; the aarch64 linker, its libc and qemu-user: aarch64-replay.sh.
for pkg in gcc g++ libc6-dev libclang-dev gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
# The OpenCV oracle's Python: cv2 from PyPI, so pip (python3-pip) when missing.
need_pip=
if ! python3 -c 'import cv2, numpy' 2>/dev/null; then
  need_pip=1
  python3 -m pip --version >/dev/null 2>&1 || need_apt+=(python3-pip)
fi
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "installing ${need_apt[*]}"
  "${sudo[@]}" apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi
rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi aarch64-unknown-linux-gnu >/dev/null 2>&1 \
  || rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi aarch64-unknown-linux-gnu
for c in clippy rustfmt; do
  rustup component list --installed | grep -q "^$c" || rustup component add "$c"
done
if [ -n "$need_pip" ]; then
  # Debian's own python3 is "externally managed" (PEP 668): pip refuses to
  # install beside apt's packages unless told to; on a CI machine that is
  # what we want. Older pips ignore the variable.
  PIP_BREAK_SYSTEM_PACKAGES=1 PIP_ROOT_USER_ACTION=ignore \
    python3 -m pip install -q opencv-python-headless numpy
  python3 -c 'import cv2, numpy'
fi
# The real photographs live beside the checkout (../shared), never in it.
shared=${LASERLINE_SHARED:-$root/../shared}
if [ ! -d "$shared/data/real" ]; then
  echo "ci/test.sh: no real photographs at $shared/data/real: put the shared folder beside the checkout or set LASERLINE_SHARED" >&2
  exit 1
fi
LASERLINE_SHARED=$(cd "$shared" && pwd)
export LASERLINE_SHARED

step "fmt"
cargo fmt --all -- --check

step "clippy"
cargo clippy --workspace --all-targets -- -D warnings

step "no_std kernel builds"
# Both targets in one cargo call, so that they build side by side.
no_std=(--target thumbv7em-none-eabihf --target thumbv6m-none-eabi)
cargo build -q -p laserline-kernel "${no_std[@]}"
cargo build -q -p laserline-kernel "${no_std[@]}" --features defmt
# thumbv6m has no std, so the builds above prove the kernel needs none;
# alloc exists there, so look for it.
if grep -rnE 'extern crate alloc|alloc::' kernel/src; then
  echo "the kernel must not use alloc"; exit 1
fi

step "cargo test (unit, property, simulator, real photographs, end to end)"
cargo test --workspace
# The binaries the end-to-end tests above ran, for the steps below:
# `laserline` for the oracle, aarch64-replay.sh and vm.sh,
# `laserline-compare` for bench_smoke.sh. They are the test build: the
# dependencies are optimised, the app's own code is not, and neither is
# the kernel's detector, which is generic and so compiled in the app that
# instantiates it; debug assertions and overflow checks are on. Building
# them again (a release `laserline`, a `cargo run` of the benches alone)
# cost CI a second compile of their dependencies, with other features:
# 111 s and 25 s of a cold run. The oracle takes 15 s with this
# `laserline`, 7 s with a release one. The optimised kernel is what the
# simulator suites (the tests crate, optimised) and the kernel's own tests
# (optimised, and at release in the next step, against the scalar
# references) run.
# One `cargo test --no-run` lists every artifact; each binary is picked
# from that list.
artifacts=$(cargo test -q --workspace --no-run --message-format=json 2>/dev/null)
test_bin() {
  python3 -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    t = m.get("target", {})
    if m.get("reason") == "compiler-artifact" and t.get("name") == sys.argv[1] \
            and "bin" in t.get("kind", []) and not m["profile"]["test"]:
        print(m["executable"])' "$1" <<<"$artifacts"
}
LASERLINE_BIN=$(test_bin laserline)
LASERLINE_COMPARE_BIN=$(test_bin laserline-compare)
for b in "$LASERLINE_BIN" "$LASERLINE_COMPARE_BIN"; do
  [ -x "$b" ] || { echo "ci/test.sh: cargo test built no binary ($b)" >&2; exit 1; }
done
export LASERLINE_BIN LASERLINE_COMPARE_BIN

step "kernel for baseline x86-64 (SSE2 paths)"
# The workspace builds for x86-64-v2 (.cargo/config.toml); RUSTFLAGS
# replaces those flags, so this builds the SSE2-only paths an older CPU
# (or cargo-fuzz) takes, lint-clean, and runs the kernel's unit and
# property tests on them (not the doc examples: they show the API, ran in
# the step above, and the unit and property tests are what compare the
# SSE2 paths with the scalar reference).
RUSTFLAGS="-D warnings" CARGO_TARGET_DIR="$root/target/sse2" cargo test -q -p laserline-kernel --release --lib --tests

step "OpenCV oracle"
if [ -f tests/opencv_compare.py ]; then
  python3 tests/opencv_compare.py
fi

for extra in ci/extra.d/*.sh; do
  [ -e "$extra" ] || continue
  step "$(basename "$extra" .sh)"
  bash "$extra"
done

step "done"
printf '%s\n' "${times[@]}" "$(printf '%5d s  total' "$SECONDS")"
