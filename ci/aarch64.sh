# Sourced by the aarch64 suites in ci/extra.d/: the target, the sysroot
# qemu-aarch64 runs it with, and the tools both need. Needs rustup target
# aarch64-unknown-linux-gnu (added when missing), and the Debian packages
# gcc-aarch64-linux-gnu (the linker, .cargo/config.toml) and qemu-user.
TARGET=aarch64-unknown-linux-gnu
SYSROOT=${QEMU_LD_PREFIX:-/usr/aarch64-linux-gnu}
for tool in aarch64-linux-gnu-gcc qemu-aarch64; do
    command -v "$tool" >/dev/null || {
        echo "$(basename "$0"): $tool not found (apt install gcc-aarch64-linux-gnu qemu-user)" >&2
        exit 2
    }
done
rustup target list --installed 2>/dev/null | grep -qx "$TARGET" || rustup target add "$TARGET"
