#!/usr/bin/env bash
# Every test of laserline, from a fresh Debian machine with the Rust
# toolchain: installs what is missing (apt packages, rustup targets, Python
# packages), then runs unit/property/simulator/real-photo tests, the OpenCV
# oracle, no_std builds, clippy, fmt, a short fuzz run, the aarch64 build
# under qemu and the vivid VM tests. Stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
step() { printf '\n=== %s (%s)\n' "$1" "$(date +%T)"; }

step "setup"
need_apt=()
for pkg in libclang-dev gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "installing ${need_apt[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi
rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi aarch64-unknown-linux-gnu >/dev/null 2>&1 \
  || rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi aarch64-unknown-linux-gnu
rustup component list --installed | grep -q clippy || rustup component add clippy rustfmt
python3 -c 'import cv2, numpy' 2>/dev/null || python3 -m pip install -q opencv-python-headless numpy

step "fmt"
cargo fmt --all -- --check

step "clippy"
cargo clippy --workspace --all-targets -- -D warnings

step "no_std kernel builds"
for t in thumbv7em-none-eabihf thumbv6m-none-eabi; do
  cargo build -q -p laserline-kernel --target "$t"
  cargo build -q -p laserline-kernel --target "$t" --features defmt
done
# thumbv6m has no std, so the builds above prove the kernel needs none;
# alloc exists there, so look for it.
if grep -rnE 'extern crate alloc|alloc::' kernel/src; then
  echo "the kernel must not use alloc"; exit 1
fi

step "cargo test (unit, property, simulator, real photographs, end to end)"
cargo test --workspace

step "OpenCV oracle"
cargo build -q --release -p laserline
if [ -f tests/opencv_compare.py ]; then
  LASERLINE_BIN="$root/target/release/laserline" python3 tests/opencv_compare.py
fi

for extra in ci/extra.d/*.sh; do
  [ -e "$extra" ] || continue
  step "$(basename "$extra" .sh)"
  bash "$extra"
done

step "done"
