# The VM scenarios, sourced by /init (busybox sh). Each scenario is a
# function `sc_NAME` that prints its own `VMTEST PASS|FAIL|SKIP NAME detail`
# line; run_all runs each under a time limit so none can hang the VM.

now() { cut -d' ' -f1 /proc/uptime; }
say() { echo "vmlog [$(now)] $*"; }
pass() { echo "VMTEST PASS $*"; }
fail() { echo "VMTEST FAIL $*"; }
skip() { echo "VMTEST SKIP $*"; }

# The /dev node of vivid's video capture (vid-cap) or output (vid-out) node,
# found by name: after an unbind/bind it comes back under another number.
node() {
    for d in /sys/class/video4linux/video*; do
        [ -r "$d/name" ] || continue
        if [ "$(cat "$d/name")" = "vivid-000-$1" ]; then
            echo "/dev/${d##*/}"
            return 0
        fi
    done
    return 1
}

# Waits up to $2 seconds for file $1 to contain the text $3 (while process
# $4, if given, lives).
wait_for() {
    i=0
    while [ $i -lt $(($2 * 10)) ]; do
        grep -q "$3" "$1" 2>/dev/null && return 0
        [ -n "${4:-}" ] && ! kill -0 "$4" 2>/dev/null && return 1
        usleep 100000
        i=$((i + 1))
    done
    return 1
}

show() { sed 's/^/vmlog   | /' "$1" | tail -n "${2:-20}"; }

# --- infrastructure: vivid and the v4l crate without laserline -----------

sc_probe_capture() {
    cap=$(node vid-cap) || { fail probe_capture "no vivid capture node"; return; }
    for f in YUYV RGB3; do
        if ! vmprobe capture "$cap" $f 640x480 5 > /tmp/cap.txt 2>&1; then
            show /tmp/cap.txt
            fail probe_capture "$f: $(tail -n1 /tmp/cap.txt)"
            return
        fi
        say "$(tail -n1 /tmp/cap.txt)"
    done
    pass probe_capture "5 frames each of 640x480 YUYV and RGB3 from $cap"
}

# Sets up vivid's loop-back: HDMI input 3 <- HDMI output 1, Loop Video on,
# no text drawn over the looped picture.
loop_setup() {
    cap=$(node vid-cap) && out=$(node vid-out) || return 1
    vmprobe input "$cap" 3 > /dev/null &&
        vmprobe output "$out" 1 > /dev/null &&
        vmprobe ctrl "$cap" "Loop Video" true > /dev/null &&
        vmprobe ctrl "$cap" "OSD Text Mode" 2 > /dev/null
}

loop_teardown() {
    [ -n "${writer:-}" ] && kill "$writer" 2>/dev/null
    wait 2>/dev/null
    writer=
    vmprobe ctrl "$cap" "Loop Video" false > /dev/null 2>&1
    vmprobe input "$cap" 0 > /dev/null 2>&1
}

# Starts the writer of pattern $1 on the output node, waits until it streams.
start_writer() {
    vmprobe write "$out" 640x480 "$1" 0 > /tmp/writer.txt 2>&1 &
    writer=$!
    wait_for /tmp/writer.txt 10 "writer streaming" "$writer"
}

sc_probe_loop() {
    loop_setup 2>/tmp/err.txt || { fail probe_loop "setup: $(cat /tmp/err.txt)"; return; }
    if ! start_writer clear; then
        show /tmp/writer.txt; dmesg | tail -n 15 | sed 's/^/vmlog dmesg /'; loop_teardown
        fail probe_loop "writer did not start"; return
    fi
    vmprobe capture "$cap" YUYV 640x480 4 > /tmp/cap.txt 2>&1
    rc=$?
    loop_teardown
    show /tmp/cap.txt 6
    last=$(grep '^frame' /tmp/cap.txt | tail -n1)
    v80=$(echo "$last" | sed -n 's/.* v80=\([0-9]*\).*/\1/p')
    v50=$(echo "$last" | sed -n 's/.* v50=\([0-9]*\).*/\1/p')
    # The simulated laser row is strongly red (V ~ 200), the floor neutral (V ~ 128).
    if [ $rc = 0 ] && [ "${v80:-0}" -gt 180 ] && [ "${v50:-0}" -gt 118 ] && [ "${v50:-0}" -lt 138 ]; then
        pass probe_loop "looped laser frame seen on $cap (V row80=$v80 row50=$v50)"
    else
        fail probe_loop "capture rc=$rc, V row80=${v80:-?} row50=${v50:-?}: not the written frame"
    fi
}

SCENARIOS="probe_capture probe_loop"

run_all() {
    set -o pipefail
    for s in $SCENARIOS; do
        if [ -n "$ONLY" ] && ! echo " $ONLY " | grep -q " $s "; then
            continue
        fi
        say "scenario $s"
        # A scenario runs in a subshell under a time limit: a hang fails it,
        # not the whole VM; one that ends without a verdict fails too.
        timeout 40 sh -c ". /tests/config; . /tests/scenarios.sh; sc_$s" 2>&1 | tee /tmp/sc.out
        rc=$?
        if ! grep -qE "^VMTEST (PASS|FAIL|SKIP) $s( |\$)" /tmp/sc.out; then
            if [ $rc = 143 ] || [ $rc = 124 ]; then
                fail "$s" "timed out after 40 s"
            else
                fail "$s" "ended (status $rc) without a verdict"
            fi
        fi
    done
}
