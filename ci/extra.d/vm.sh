#!/usr/bin/env bash
# The live path against a real V4L2 driver: tests/vm/run.sh boots Debian's
# kernel with vivid under QEMU and runs the `laserline run` scenarios
# (docs/VM_TESTS.md). Installs qemu-system-x86, linux-image-amd64 and
# busybox-static when missing (about 1.5 min once); then about 40 s: the
# small vmprobe build, the initramfs, and the VM itself (~20 s). Under
# ci/test.sh it tests the `laserline` binary the end-to-end tests ran
# (LASERLINE_BIN); alone, tests/vm/run.sh builds the release one.
#
# Where QEMU or a kernel with vivid cannot be had (not root, no apt, no
# network) it says so and exits 0: a skip, not a pass of anything.
set -euo pipefail
cd "$(dirname "$0")/../.."
export LASERLINE_VM_SKIP_UNAVAILABLE=1
# `run` exists: a binary without it is a failure, not a skip.
export LASERLINE_VM_REQUIRE_RUN=1
[ -z "${LASERLINE_BIN:-}" ] || export LASERLINE_VM_LASERLINE=$LASERLINE_BIN
exec bash tests/vm/run.sh
