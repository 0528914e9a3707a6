#!/usr/bin/env bash
# The kernel's unit and property tests built for aarch64 (the Raspberry
# Pi 4) and run under qemu-aarch64. The native run tests the x86-64 paths;
# several of the kernel's paths exist only on aarch64 (the smoothing's
# levels and their aarch64 cost model, 32-pixel scoring blocks, the
# histogram's 64-bit loads), and only this run tests them against the
# scalar references. The unoptimised `aarch64-ci` profile (Cargo.toml), as
# aarch64-replay.sh uses: the code paths are the same, the build shorter.
#
# Needs: rustup target aarch64-unknown-linux-gnu, gcc-aarch64-linux-gnu
# (the linker, .cargo/config.toml) and qemu-user.
set -euo pipefail
cd "$(dirname "$0")/../.."
# TARGET, SYSROOT and the tools' check.
. ci/aarch64.sh
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="qemu-aarch64 -L $SYSROOT"
cargo test -q --profile aarch64-ci --target "$TARGET" -p laserline-kernel --lib --tests
