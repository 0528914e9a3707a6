#!/usr/bin/env bash
# The live-path tests: boots Debian's own kernel under QEMU (TCG) with a tiny
# busybox initramfs, loads the `vivid` V4L2 test driver, and runs the
# scenarios in tests/vm/guest/scenarios.sh against it (capture, loop-back of
# simulated laser frames, camera unplug, stalled stream). Results come back
# over the serial console as `VMTEST PASS|FAIL|SKIP name detail` lines; this
# script prints them and a closing `vm: N passed, M failed, K skipped` line,
# and exits 1 if anything failed or the VM did not finish.
#
# Usage (from anywhere): bash tests/vm/run.sh
# Environment:
#   LASERLINE_VM_ONLY="a b"   run only these scenarios (names as printed)
#   LASERLINE_VM_TIMEOUT=150  seconds (wall clock) before the VM is killed
#   LASERLINE_VM_ICOUNT=0     QEMU -icount shift (guest ns per instruction =
#                             2^shift; deterministic guest time), or off
#   LASERLINE_VM_WORK=DIR     scratch dir (default target/vm)
#   LASERLINE_VM_LASERLINE=FILE  test this laserline instead of target/release/laserline
#   LASERLINE_VM_NO_INSTALL=1 never apt-get install; fail if something is missing
#   LASERLINE_VM_SKIP_UNAVAILABLE=1  when QEMU, a kernel with vivid or busybox
#                             cannot be had (not installed and no way to
#                             install), say why and exit 0 (CI on a machine
#                             without them)
#   LASERLINE_VM_VIVID_DEBUG=1  load vivid with vivid_debug=1 (messages in dmesg)
#   LASERLINE_VM_REQUIRE_RUN=1  fail (instead of skip) when `laserline run` is absent
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
WORK=${LASERLINE_VM_WORK:-$ROOT/target/vm}
VM_TIMEOUT=${LASERLINE_VM_TIMEOUT:-150}
T_START=$(date +%s)

log() { echo "vm: $*" >&2; }
# Nothing to test with (no QEMU, kernel or busybox, and no way to get them):
# a skip with the reason when the caller allows it, else a failure.
unavailable() {
    if [ "${LASERLINE_VM_SKIP_UNAVAILABLE:-}" = 1 ]; then
        echo "vm: skipped: $*"
        exit 0
    fi
    die "$*"
}
# A harness failure still ends with the summary line, so CI shows it plainly.
die() {
    echo "vm: error: $*" >&2
    echo "vm: 0 passed, 1 failed"
    exit 1
}

# --- 1. host packages -------------------------------------------------------
find_kernel() {
    # The newest installed kernel whose modules include vivid.
    local k ver
    for k in $(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -rV); do
        ver=${k#/boot/vmlinuz-}
        if [ -r "/lib/modules/$ver/modules.dep" ] &&
            grep -qE '/vivid\.ko(\.[a-z]+)?:' "/lib/modules/$ver/modules.dep"; then
            echo "$ver"
            return 0
        fi
    done
    return 1
}

# busybox must be static (it is the whole userland); a dynamic program
# has "lib => path" lines in ldd's answer.
is_static() { [ -x "$1" ] && ! LC_ALL=C ldd "$1" 2>&1 | grep -q '=>'; }

busybox_static() {
    local b
    for b in /bin/busybox /usr/bin/busybox; do
        if is_static "$b"; then
            echo "$b"
            return 0
        fi
    done
    return 1
}

need_install=()
command -v qemu-system-x86_64 >/dev/null || need_install+=(qemu-system-x86)
command -v cpio >/dev/null || need_install+=(cpio)
busybox_static >/dev/null || need_install+=(busybox-static)
find_kernel >/dev/null || need_install+=(linux-image-amd64)
# The v4l crate runs bindgen at build time (libclang).
ldconfig -p 2>/dev/null | grep -q 'libclang.*\.so' || need_install+=(libclang-dev)
if [ ${#need_install[@]} -gt 0 ]; then
    if [ "${LASERLINE_VM_NO_INSTALL:-}" = 1 ] || [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
        unavailable "missing ${need_install[*]} (install with: apt-get install ${need_install[*]})"
    fi
    log "installing ${need_install[*]}"
    export DEBIAN_FRONTEND=noninteractive
    timeout 300 apt-get update -qq >&2 || unavailable "apt-get update failed (no network?)"
    timeout 600 apt-get install -y -qq --no-install-recommends "${need_install[@]}" >&2 ||
        unavailable "apt-get install ${need_install[*]} failed"
    log "installed in $(($(date +%s) - T_START)) s"
fi
KVER=$(find_kernel) || unavailable "no /boot/vmlinuz-* with vivid in /lib/modules/<version>/modules.dep"
KERNEL=/boot/vmlinuz-$KVER
MODDIR=/lib/modules/$KVER
BUSYBOX=$(busybox_static) || unavailable "no statically linked busybox (Debian package busybox-static)"
[ -r "$KERNEL" ] || unavailable "$KERNEL is not readable"
log "kernel $KVER, busybox $BUSYBOX"

# --- 2. the programs ---------------------------------------------------------
# The host's own builds, dynamically linked: the initramfs gets the shared
# libraries they need (section 4). Under CI, `laserline` is the binary
# ci/test.sh's end-to-end tests already ran (LASERLINE_VM_LASERLINE, from
# ci/extra.d/vm.sh), so this costs nothing there; alone, the release build.
# A static build would recompile every dependency for a second target.
cd "$ROOT"
T_BUILD=$(date +%s)
if [ -n "${LASERLINE_VM_LASERLINE:-}" ]; then
    log "building vmprobe (release); laserline: $LASERLINE_VM_LASERLINE"
else
    log "building vmprobe and laserline (release)"
fi
timeout 900 cargo build --release --quiet \
    --manifest-path tests/vm/probe/Cargo.toml --target-dir "$ROOT/target" >&2 ||
    die "building tests/vm/probe failed"
PROBE=$ROOT/target/release/vmprobe
LASERLINE=${LASERLINE_VM_LASERLINE:-}
if [ -z "$LASERLINE" ]; then
    timeout 900 cargo build --release --quiet -p laserline >&2 ||
        die "building laserline failed"
    LASERLINE=$ROOT/target/release/laserline
fi
for b in "$PROBE" "$LASERLINE"; do
    [ -x "$b" ] || die "$b was not built"
done
log "built in $(($(date +%s) - T_BUILD)) s"
HAVE_RUN=0
if "$LASERLINE" run --help >/dev/null 2>&1; then
    HAVE_RUN=1
elif [ "${LASERLINE_VM_REQUIRE_RUN:-}" = 1 ]; then
    die "laserline has no 'run' subcommand"
fi

# --- 3. expected decisions of the loop-back frames -------------------------
# The frames the guest writes into vivid's output node are rendered here as
# PPM and given to `laserline replay` (eight times each, so any hysteresis
# has settled): what it decides is what `run` must decide on the same
# content looped back through the driver. Separately the decisions are
# checked against what the patterns were drawn to mean.
HOST_RESULTS=()
EXPECT=""
mkdir -p "$WORK/frames"
for p in clear gap-left none; do
    "$PROBE" render 640x480 "$p" "$WORK/frames/$p.ppm" || die "vmprobe render $p failed"
    copies=()
    for _ in 1 2 3 4 5 6 7 8; do copies+=("$WORK/frames/$p.ppm"); done
    d=$("$LASERLINE" replay "${copies[@]}" |
        tail -n1 | sed -n 's/.*"decision":"\([a-z]*\)".*/\1/p')
    [ -n "$d" ] || die "laserline replay gave no decision for $WORK/frames/$p.ppm"
    case "$p" in
        clear) want=forward ;;    # an unbroken floor line
        gap-left) want=right ;;   # line missing over the corridor's left half
        none) want=stop ;;        # no line at all
    esac
    if [ "$d" = "$want" ]; then
        HOST_RESULTS+=("PASS host_pattern_$p replay decides $d, as drawn")
    else
        HOST_RESULTS+=("FAIL host_pattern_$p replay decides $d, the pattern was drawn to mean $want")
    fi
    EXPECT="$EXPECT ${p}=$d"
done
for r in "${HOST_RESULTS[@]}"; do echo "VMTEST $r" >&2; done

# --- 4. initramfs -----------------------------------------------------------
rm -rf "$WORK/root"
mkdir -p "$WORK/root"/{bin,dev,proc,sys,tmp,modules,tests}
R=$WORK/root
cp "$BUSYBOX" "$R/bin/busybox"
cp "$PROBE" "$R/bin/vmprobe"
cp "$LASERLINE" "$R/bin/laserline"
# Debug info is no use in the guest and triples the image.
if command -v strip >/dev/null; then strip "$R/bin/vmprobe" "$R/bin/laserline"; fi
# The shared libraries of the two programs (and the ELF interpreter), at the
# paths ldd found them, so the guest's loader finds them the same way.
for b in "$PROBE" "$LASERLINE"; do
    is_static "$b" && continue
    libs=$(LC_ALL=C ldd "$b" | grep -oE '/[^ ]+' | sort -u) || die "ldd $b failed"
    [ -n "$libs" ] || die "ldd found no libraries for $b"
    for lib in $libs; do
        mkdir -p "$R$(dirname "$lib")"
        cp -L "$lib" "$R$lib" || die "cannot copy $lib for $b"
    done
done
cp "$ROOT/tests/vm/guest/init" "$R/init"
cp "$ROOT/tests/vm/guest/scenarios.sh" "$R/tests/"
chmod +x "$R/init"

# vivid and its dependencies in load order (a module after everything it
# needs), from modules.dep; compressed modules are unpacked here so the
# guest's busybox insmod needs no decompressor.
declare -A DEPS=() SEEN=()
while IFS= read -r line; do
    mod=${line%%:*}
    DEPS[$mod]=${line#*:}
done < "$MODDIR/modules.dep"
ORDER=()
visit() {
    local m=$1 d
    [ -n "${SEEN[$m]:-}" ] && return 0
    SEEN[$m]=1
    [ -n "${DEPS[$m]+x}" ] || die "$m is not in $MODDIR/modules.dep"
    for d in ${DEPS[$m]}; do visit "$d"; done
    ORDER+=("$m")
}
VIVID=$(grep -oE '^[^:]*/vivid\.ko(\.[a-z]+)?' "$MODDIR/modules.dep" | head -n1)
visit "$VIVID"
: > "$R/modules/order"
for m in "${ORDER[@]}"; do
    base=$(basename "$m")
    case "$base" in
        *.ko) cp "$MODDIR/$m" "$R/modules/$base" ;;
        *.ko.xz) xz -dc "$MODDIR/$m" > "$R/modules/${base%.xz}" || die "cannot unpack $m (xz)" ;;
        *.ko.zst) zstd -qdc "$MODDIR/$m" > "$R/modules/${base%.zst}" || die "cannot unpack $m (zstd)" ;;
        *.ko.gz) gzip -dc "$MODDIR/$m" > "$R/modules/${base%.gz}" || die "cannot unpack $m (gzip)" ;;
        *) die "unknown module file $m" ;;
    esac
    base=${base%.xz}; base=${base%.zst}; base=${base%.gz}
    echo "$base" >> "$R/modules/order"
done
log "modules: $(tr '\n' ' ' < "$R/modules/order")"

cat > "$R/tests/config" <<EOF
HAVE_RUN=$HAVE_RUN
EXPECT="$EXPECT"
ONLY="${LASERLINE_VM_ONLY:-}"
VIVID_DEBUG=${LASERLINE_VM_VIVID_DEBUG:-0}
EOF
(cd "$R" && find . -print0 | LC_ALL=C sort -z | cpio --null -o -H newc --quiet --owner=0:0) |
    gzip -1 > "$WORK/initramfs.gz" || die "cpio of the initramfs failed"
T_BUILT=$(date +%s)
log "initramfs $(du -h "$WORK/initramfs.gz" | cut -f1), built in $((T_BUILT - T_START)) s"

# --- 5. boot ----------------------------------------------------------------
CONSOLE=$WORK/console.log
# Guest time from the instruction count (-icount): 2^shift ns per guest
# instruction, idle time skipped. The frame periods, the watchdog and the
# timings the scenarios check are then the same however loaded the host is.
# Without it (LASERLINE_VM_ICOUNT=off) guest time is host time, and on a
# loaded host the stop-within-two-frame-periods margins shrink.
ICOUNT=
if [ "${LASERLINE_VM_ICOUNT:-0}" != off ]; then
    ICOUNT="-icount shift=${LASERLINE_VM_ICOUNT:-0},sleep=off"
fi
# The CPU: the host builds for x86-64-v2 (.cargo/config.toml), and TCG's
# default CPU (qemu64) has no SSSE3 or SSE4: the programs died there of an
# illegal instruction. Nehalem is the first CPU of that level.
# LASERLINE_VM_CPU=qemu64 shows what a user of an older CPU sees.
VM_CPU=${LASERLINE_VM_CPU:-Nehalem}
log "booting (TCG, $VM_CPU, timeout ${VM_TIMEOUT}s); serial console in $CONSOLE"
set +e
timeout --kill-after=5 "$VM_TIMEOUT" qemu-system-x86_64 \
    -accel tcg -cpu "$VM_CPU" -m 512 -smp 1 -nographic -no-reboot $ICOUNT \
    -nodefaults -serial stdio -monitor none \
    -kernel "$KERNEL" -initrd "$WORK/initramfs.gz" \
    -append "console=ttyS0 quiet loglevel=3 panic=-1" \
    < /dev/null 2>&1 | tr -d '\r' | sed -u 's/\x1b\[[0-9;?]*[a-zA-Z]//g; s/\x1bc//g' | tee "$CONSOLE" | grep --line-buffered -E '^(VMTEST|vmlog)' >&2
QEMU_RC=${PIPESTATUS[0]}
set -e
T_END=$(date +%s)
log "VM ran $((T_END - T_BUILT)) s (qemu exit $QEMU_RC)"

# --- 6. summary -------------------------------------------------------------
finished=1
if ! grep -q '^VMTEST END' "$CONSOLE"; then
    finished=0
    if [ "$QEMU_RC" = 124 ] || [ "$QEMU_RC" = 137 ]; then
        log "the VM did not finish within ${VM_TIMEOUT}s; last console lines:"
    else
        log "the VM stopped before the scenarios ended; last console lines:"
    fi
    tail -n 30 "$CONSOLE" >&2
fi
RESULTS=$WORK/results.txt
{
    printf 'VMTEST %s\n' "${HOST_RESULTS[@]}"
    grep -E '^VMTEST (PASS|FAIL|SKIP) ' "$CONSOLE" || true
    [ $finished = 1 ] || echo "VMTEST FAIL vm did not finish (qemu exit $QEMU_RC)"
} > "$RESULTS"
pass=$(grep -c '^VMTEST PASS ' "$RESULTS" || true)
fail=$(grep -c '^VMTEST FAIL ' "$RESULTS" || true)
skip=$(grep -c '^VMTEST SKIP ' "$RESULTS" || true)
sed 's/^VMTEST /  /' "$RESULTS"
echo "vm: $pass passed, $fail failed, $skip skipped"
[ "$fail" = 0 ]
