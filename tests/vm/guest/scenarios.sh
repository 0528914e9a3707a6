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

# --- laserline run ----------------------------------------------------------

# Frame lines carry "seq"; event lines (watchdog, device_lost, ...) do not.
frame_lines() { grep '"seq":' "$1"; }
decisions() { frame_lines "$1" | sed -n 's/.*"decision":"\([a-z]*\)".*/\1/p'; }

need_run() {
    [ "$HAVE_RUN" = 1 ] && return 0
    skip "$1" "this laserline has no 'run' subcommand"
    return 1
}

# Starts `laserline run "$@"` in the background, its stdout time-stamped by
# `vmprobe stamp` (boot clock, ms) into /tmp/run.txt, stderr in /tmp/run.err;
# sets $lpid.
start_run() {
    rm -f /tmp/run.fifo /tmp/run.txt /tmp/run.err
    mkfifo /tmp/run.fifo
    vmprobe stamp < /tmp/run.fifo > /tmp/run.txt &
    stamper=$!
    laserline run "$@" > /tmp/run.fifo 2> /tmp/run.err &
    lpid=$!
}

# Waits up to $3 s until /tmp/run.txt has $1 or more lines matching $2.
wait_lines() {
    i=0
    while [ $i -lt $(($3 * 10)) ]; do
        [ "$(grep -c "$2" /tmp/run.txt 2>/dev/null)" -ge "$1" ] && return 0
        kill -0 "$lpid" 2>/dev/null || return 1
        usleep 100000
        i=$((i + 1))
    done
    return 1
}

# Frame lines after the first line matching $1.
frames_after() { awk -v re="$1" '$0 ~ re { on = 1; next } on && /"seq":/' /tmp/run.txt | wc -l; }

# Waits up to $2 s for $3 frame lines after the first line matching $1.
wait_frames_after() {
    i=0
    while [ "$(frames_after "$1")" -lt "$3" ]; do
        [ $i -ge $(($2 * 10)) ] && return 1
        kill -0 "$lpid" 2>/dev/null || return 1
        usleep 100000; i=$((i + 1))
    done
}

# The laser pin, when this laserline can simulate its GPIO (`--gpio-mock
# DIR`: each pin a file DIR/<BCM> holding 0 or 1). Without it the laser
# checks are reported as skipped.
LASER_PIN=17
gpio_args() {
    if laserline run --help 2>/dev/null | grep -q -- '--gpio-mock'; then
        rm -rf /tmp/gpio; mkdir -p /tmp/gpio
        echo "--laser-pin $LASER_PIN --gpio-mock /tmp/gpio"
    fi
}
laser() { cat "/tmp/gpio/$LASER_PIN" 2>/dev/null || echo "?"; }

# Stops laserline with SIGINT; sets $lrc to its exit status.
stop_run() {
    kill -INT "$lpid" 2>/dev/null
    wait "$lpid"
    lrc=$?
    wait "$stamper" 2>/dev/null
}

# The stamp (ms) of the first line in /tmp/run.txt at or after $1 ms that
# matches $2.
stamp_of() {
    awk -v t="$1" -v re="$2" '$1 >= t && $0 ~ re { print $1; exit }' /tmp/run.txt
}

# The watchdog limit laserline chose, from its stderr ("watchdog N ms").
watchdog_ms() { sed -n 's/.*watchdog \([0-9]*\) ms.*/\1/p' /tmp/run.err | head -n1; }

# 1. `run` captures N frames in YUYV and in RGB24, one JSON line each, exit 0.
sc_run_capture() {
    need_run run_capture || return
    cap=$(node vid-cap) || { fail run_capture "no vivid capture node"; return; }
    n=6
    for f in yuyv rgb3; do
        laserline run --device "$cap" --size 640x480 --format $f --fps 5 --frames $n \
            > /tmp/run.txt 2> /tmp/run.err
        rc=$?
        frames=$(frame_lines /tmp/run.txt | wc -l)
        decided=$(decisions /tmp/run.txt | grep -cE '^(forward|left|right|stop)$')
        notjson=$(grep -cv '^{.*}$' /tmp/run.txt)
        faults=$(grep -c '"fault"' /tmp/run.txt)
        say "$f: exit $rc, $frames frame lines, $decided decisions, $faults faults; $(tail -n1 /tmp/run.err)"
        if [ $rc != 0 ] || [ "$frames" != $n ] || [ "$decided" != $n ] || [ "$notjson" != 0 ] || [ "$faults" != 0 ]; then
            show /tmp/run.txt 8; show /tmp/run.err 5
            fail run_capture "$f: exit $rc, $frames of $n frame lines, $decided decisions, $notjson non-JSON lines, $faults faults"
            return
        fi
    done
    pass run_capture "$n frames each of 640x480 yuyv and rgb3 from $cap, one JSON line each, exit 0"
}

# 2. Loop-back: simulated laser frames written to vivid's output node come
# back on the capture node; `run` must decide what `replay` decided on the
# same frames on the host ($EXPECT).
sc_run_loopback() {
    need_run run_loopback || return
    loop_setup 2>/tmp/err.txt || { fail run_loopback "setup: $(cat /tmp/err.txt)"; return; }
    summary=
    for pe in $EXPECT; do
        p=${pe%%=*}; want=${pe#*=}
        if ! start_writer "$p"; then
            show /tmp/writer.txt; loop_teardown
            fail run_loopback "$p: writer did not start"; return
        fi
        # HDMI input: vivid runs it at 60 fps whatever is asked, which TCG
        # cannot keep; the watchdog is not under test here.
        laserline run --device "$cap" --size 640x480 --format yuyv --frames 8 \
            --watchdog-ms 3000 > /tmp/run.txt 2> /tmp/run.err
        rc=$?
        kill "$writer" 2>/dev/null; wait "$writer" 2>/dev/null; writer=
        # The last three frames, once any hysteresis has settled.
        got=$(decisions /tmp/run.txt | tail -n 3 | tr '\n' ' ')
        say "$p: want $want, got $(decisions /tmp/run.txt | tr '\n' ' ')(exit $rc)"
        if [ $rc != 0 ] || [ "$got" != "$want $want $want " ]; then
            show /tmp/run.txt 4; show /tmp/run.err 4
            loop_teardown
            fail run_loopback "$p: want $want, last three frames: ${got:-none} (exit $rc)"
            return
        fi
        summary="$summary $p->$want"
    done
    loop_teardown
    pass run_loopback "looped frames decided as replay decided them:$summary"
}

# 3. The camera vanishes while streaming. $1 names the variant:
#   unbind   sysfs unbind of vivid.0, later bind (a hot unplug);
#   rmmod    unbind, rmmod vivid, later insmod vivid (the driver goes away);
#   disconnect  vivid's "Disconnect" control (a USB-style disconnect that
#            ends when every handle is closed: laserline must close and
#            reopen).
# Checks: a stop line within two frame periods, laser pin off, no frames
# while gone, still running and retrying, back and streaming again after the
# device returns, exit 0 on SIGINT.
unplug() {
    v=$1; name=run_$1
    cap=$(node vid-cap) || { fail $name "no vivid capture node"; return; }
    gpio=$(gpio_args)
    start_run --device "$cap" --size 640x480 --format yuyv --fps 5 $gpio
    if ! wait_lines 3 '"seq":' 15; then
        show /tmp/run.txt 5; show /tmp/run.err 5; stop_run
        fail $name "no frames before the unplug"; return
    fi
    wd=$(watchdog_ms)
    laser_before=$(laser)
    t0=$(vmprobe now)
    case $v in
        unbind|rmmod) echo vivid.0 > /sys/bus/platform/drivers/vivid/unbind ;;
        disconnect) vmprobe ctrl "$cap" "Disconnect" press > /dev/null ;;
    esac
    if ! wait_lines 1 device_lost 5; then
        show /tmp/run.txt 5; show /tmp/run.err 5; stop_run
        [ $v = disconnect ] || echo vivid.0 > /sys/bus/platform/drivers/vivid/bind
        fail $name "no device_lost line within 5 s"; return
    fi
    t1=$(stamp_of "$t0" '"decision":"stop"')
    laser_lost=$(laser)
    gone_ok=1
    if [ $v = rmmod ]; then
        # The module can go once laserline has closed its handle on the dead
        # node (it may wait out a retry backoff first).
        i=0
        until rmmod vivid 2> /tmp/err.txt; do
            i=$((i + 1))
            if [ $i -ge 50 ]; then
                gone_ok=0; say "rmmod vivid for 5 s: $(cat /tmp/err.txt)"; break
            fi
            usleep 100000
        done
        [ $gone_ok = 1 ] && say "rmmod vivid after $((i * 100)) ms"
    fi
    if [ $v != disconnect ]; then
        # Gone for a while: laserline must keep retrying, not exit.
        sleep 2
    fi
    alive=0; kill -0 "$lpid" 2>/dev/null && alive=1
    # When the device returns: now, or (disconnect) as soon as laserline has
    # closed its handle, which may already have happened.
    t2=$(vmprobe now)
    [ $v = disconnect ] && t2=$t0
    case $v in
        unbind) echo vivid.0 > /sys/bus/platform/drivers/vivid/bind ;;
        rmmod) if [ $gone_ok = 1 ]; then
                   load_vivid 2> /tmp/err.txt || { gone_ok=0; say "insmod vivid: $(cat /tmp/err.txt)"; }
               else
                   echo vivid.0 > /sys/bus/platform/drivers/vivid/bind
               fi ;;
    esac
    # Frames seen while gone: between device_lost and device_back.
    back=0; wait_lines 1 device_back 15 && back=1
    gone_frames=$(awk '/device_lost/ { on = 1; next } /device_back/ { on = 0 } on && /"seq":/' /tmp/run.txt | wc -l)
    resumed=0; [ $back = 1 ] && wait_frames_after device_back 10 2 && resumed=1
    laser_back=$(laser)
    tb=$(stamp_of "$t2" device_back)
    stop_run
    laser_end=$(laser)
    shutdown=$(grep -c '"shutdown"' /tmp/run.txt)
    dt=$(( ${t1:-999999} - t0 ))
    say "$v: ->stop ${dt} ms (limit ${wd:-?} ms), alive while gone $alive, frames while gone $gone_frames, ->back $(( ${tb:-999999} - t2 )) ms, resumed $resumed, exit $lrc, laser $laser_before/$laser_lost/$laser_back/$laser_end"
    if [ -z "$wd" ] || [ "$dt" -gt "$wd" ] || [ $alive != 1 ] || [ "$gone_frames" != 0 ] || [ $gone_ok != 1 ] ||
        [ $back != 1 ] || [ $resumed != 1 ] || [ "$lrc" != 0 ] || [ "$shutdown" != 1 ]; then
        show /tmp/run.txt 12; show /tmp/run.err 5
        fail $name "->stop ${dt} ms (limit ${wd:-?}), retrying $alive, frames while gone $gone_frames, back $back, resumed $resumed, exit $lrc, shutdown lines $shutdown"
        return
    fi
    if [ -z "$gpio" ]; then
        skip ${name}_laser "laserline run has no --gpio-mock, the laser pin cannot be watched"
    elif [ "$laser_before$laser_lost$laser_back$laser_end" = 1010 ]; then
        pass ${name}_laser "laser pin on, off when lost, on when back, off at exit"
    else
        fail ${name}_laser "laser pin before/lost/back/exit: $laser_before/$laser_lost/$laser_back/$laser_end, want 1/0/1/0"
    fi
    pass $name "stop ${dt} ms after the $v (two frame periods: $wd ms), retried, resumed, exit 0 on SIGINT"
}
sc_run_unbind() { need_run run_unbind && unplug unbind; }
sc_run_rmmod() { need_run run_rmmod && unplug rmmod; }
sc_run_disconnect() { need_run run_disconnect && unplug disconnect; }

# 4. A stalled stream (vivid drops every buffer): the watchdog says stop
# within two frame periods of the last frame; frames come back when the
# drops end.
sc_run_stall() {
    need_run run_stall || return
    cap=$(node vid-cap) || { fail run_stall "no vivid capture node"; return; }
    start_run --device "$cap" --size 640x480 --format yuyv --fps 5
    if ! wait_lines 3 '"seq":' 15; then
        show /tmp/run.txt 5; show /tmp/run.err 5; stop_run
        fail run_stall "no frames before the stall"; return
    fi
    wd=$(watchdog_ms)
    t0=$(vmprobe now)
    vmprobe ctrl "$cap" "Percentage of Dropped Buffers" 100 > /dev/null
    wait_lines 1 '"watchdog"' 5
    t1=$(stamp_of "$t0" '"watchdog"')
    # The last frame before the watchdog line, and the line's decision.
    tl=$(awk -v t="${t1:-0}" '$1 <= t && /"seq":/ { s = $1 } END { print s }' /tmp/run.txt)
    wline=$(grep '"watchdog"' /tmp/run.txt | head -n1)
    vmprobe ctrl "$cap" "Percentage of Dropped Buffers" 0 > /dev/null
    back=0; wait_lines 1 frames_back 10 && back=1
    stop_run
    gap=$(( ${t1:-999999} - ${tl:-0} ))
    say "last frame->watchdog ${gap} ms (limit ${wd:-?} ms), frames back: $back, exit $lrc"
    # One frame period of slack on top of the limit: the watchdog polls, and
    # the guest's scheduler under TCG is coarse.
    slack=$(( ${wd:-0} / 2 ))
    if [ -z "$wd" ] || [ -z "$t1" ] || [ "$gap" -gt $((wd + slack)) ] ||
        ! echo "$wline" | grep -q '"decision":"stop"' || [ $back != 1 ] || [ "$lrc" != 0 ]; then
        show /tmp/run.txt 10; show /tmp/run.err 5
        fail run_stall "last frame->watchdog ${gap} ms (limit ${wd:-?}+$slack), stop: $(echo "$wline" | grep -c stop), back $back, exit $lrc"
        return
    fi
    pass run_stall "watchdog stop ${gap} ms after the last frame (limit $wd ms), frames back after the stall, exit 0"
}

SCENARIOS="probe_capture probe_loop run_capture run_loopback run_unbind run_rmmod run_disconnect run_stall"

load_vivid() {
    insmod /modules/vivid.ko n_devs=1 node_types=0x101 vivid_debug=${VIVID_DEBUG:-0}
}

# Puts vivid back (loaded, bound, capture node present) if a scenario left
# it otherwise, so one failure does not cascade.
ensure_vivid() {
    node vid-cap > /dev/null && return 0
    [ -d /sys/module/vivid ] || load_vivid
    [ -e /sys/bus/platform/drivers/vivid/vivid.0 ] || echo vivid.0 > /sys/bus/platform/drivers/vivid/bind
    i=0
    until node vid-cap > /dev/null; do
        [ $i -ge 20 ] && { say "vivid could not be restored"; return 1; }
        usleep 100000; i=$((i + 1))
    done
}

run_all() {
    set -o pipefail
    for s in $SCENARIOS; do
        if [ -n "$ONLY" ] && ! echo " $ONLY " | grep -q " $s "; then
            continue
        fi
        ensure_vivid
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
