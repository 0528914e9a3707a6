#!/usr/bin/env bash
# A short fuzz run: every cargo-fuzz target (four) for FUZZ_SECONDS (default
# 20) from its seed corpus, through fuzz/smoke.sh. With only a stable
# toolchain (as on CI) it builds with RUSTC_BOOTSTRAP=1; cargo-fuzz is
# installed first when missing (about 75 s of CPU). A crash, panic, hang or
# OOM fails CI, and the log names the input and prints its bytes.
#
# No sanitizer here (FUZZ_SANITIZER=address to have one): the kernel and the
# app are safe Rust, so what a short run can find is a panic, an overflow
# check, a hang or unbounded memory, which need none; without ASan the
# targets run 3-6 times as many inputs in the same time and the cold build
# (about 2 min of 2 cores) takes a fifth less.
#
# First the targets' own lints and format: the fuzz crate is a workspace
# of its own, which the main `cargo clippy --workspace` does not reach;
# without libFuzzer's C++ (fuzz/Cargo.toml), which lints need not compile.
set -euo pipefail
cd "$(dirname "$0")/../.."
(cd fuzz && cargo fmt --check && RUSTC_BOOTSTRAP=1 cargo clippy -q --bins --no-default-features -- -D warnings)
FUZZ_SANITIZER=${FUZZ_SANITIZER:-none} exec bash fuzz/smoke.sh "${FUZZ_SECONDS:-20}"
