#!/usr/bin/env python3
"""Blob statistics of `laserline replay --blobs` against OpenCV.

Generates a deterministic set of grey images (random densities and
adversarial shapes, 1x1 up to 1640x1232) in a temporary folder, runs the
built binary over the folder at 4- and 8-connectivity (whole frame, and a
stripe with an area filter), and compares every blob of every frame with
`cv2.connectedComponentsWithStats` on the same thresholded pixels: area,
left, top, width, height exactly (as sorted multisets), centroids within
1e-6.

A frame with more blobs than the app keeps (1024) must say `"overflow":true`
and `"decision":"stop"`, and the blobs it lists must all be OpenCV's.

Usage: python3 tests/opencv_compare.py [path/to/laserline]
  (or LASERLINE_BIN=...; default: the newer of target/release/laserline and
  target/debug/laserline). Needs numpy and opencv-python-headless.
Prints `opencv-compare: N passed, M failed` and exits 1 on any mismatch.
"""

import json
import os
import subprocess
import sys
import tempfile
from collections import defaultdict

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THRESHOLD = 127
APP_MAX_BLOBS = 1024  # B of pi-app's AppDetector
TOL = 1e-6

# (stripe, min_area, max_area) runs, each at connectivity 4 and 8.
RUNS = [("0:1", 1, 1.0), ("0.3:0.8", 2, 0.5)]


def stripe_rows(fractions, h):
    """Rows [top, bottom) for `--stripe A:B` on a frame `h` rows high, as
    the kernel's Span::from_fractions rounds them (f32 products rounded
    half away from zero); checked against the JSON line's `stripe`."""
    a, b = (np.float32(v) for v in fractions.split(":"))
    n = np.float32(h)
    top = min(int(np.floor(float(a * n) + 0.5)), h - 1)
    bottom = int(np.floor(float(b * n) + 0.5))
    return top, min(max(bottom, top + 1), h)


# ------------------------------------------------------------------ images


def checkerboard(w, h, cell, phase=0):
    y, x = np.mgrid[0:h, 0:w]
    return ((x // cell + y // cell + phase) % 2 == 0)


def comb(w, h, tooth, gap, down=True, diagonal_only=False):
    x = np.arange(w)
    in_tooth = (x % (tooth + gap)) < tooth
    m = np.tile(in_tooth, (h, 1))
    if h > 1:
        join = h - 1 if down else 0
        m[join] = ~in_tooth if diagonal_only else True
    return m


def ladder(w, h, row):
    m = np.zeros((h, w), bool)
    m[:, 0::2] = True
    for i in range(w // 2):
        m[row(i) % h, 2 * i + 1] = True
    return m


def spiral_into(m, arm, step, off):
    h, w = m.shape[0] - 2 * off, m.shape[1] - 2 * off
    if w < arm or h < arm:
        return
    hl, vl = w - arm, h - arm
    x = y = off
    m[y:y + arm, x:x + arm] = True
    seg = 0
    while True:
        n = hl if seg % 2 == 0 else vl
        if n <= 0 or (seg >= 2 and n < step // 2):
            break
        dx, dy = [(1, 0), (0, 1), (-1, 0), (0, -1)][seg % 4]
        # The brush swept along the segment covers one rectangle.
        nx, ny = x + dx * n, y + dy * n
        m[min(y, ny):max(y, ny) + arm, min(x, nx):max(x, nx) + arm] = True
        x, y = nx, ny
        if seg >= 2:
            if seg % 2 == 0:
                vl -= step
            else:
                hl -= step
        seg += 1


def spiral(w, h, arm, gap):
    m = np.zeros((h, w), bool)
    spiral_into(m, arm, arm + gap, 0)
    return m


def twin_spiral(w, h, arm, gap):
    m = np.zeros((h, w), bool)
    spiral_into(m, arm, 2 * (arm + gap), 0)
    spiral_into(m, arm, 2 * (arm + gap), arm + gap)
    return m


def rings(w, h, gap, bridges):
    m = np.zeros((h, w), bool)
    step = gap + 1
    k = 0
    while 2 * k * step < min(w, h):
        l = t = k * step
        r, b = w - 1 - k * step, h - 1 - k * step
        m[t, l:r + 1] = m[b, l:r + 1] = True
        m[t:b + 1, l] = m[t:b + 1, r] = True
        if bridges and k > 0:
            for d in range(1, step):
                m[t - step + d, l - step + d] = True
        k += 1
    return m


def border_dots(w, h):
    y, x = np.mgrid[0:h, 0:w]
    edge = (x == 0) | (y == 0) | (x == w - 1) | (y == h - 1)
    return edge & ((x + y) % 2 == 0)


def corners(w, h):
    m = np.zeros((h, w), bool)
    for y in (0, h - 1):
        for x in (0, w - 1):
            m[y, x] = True
    return m


def staircase(w, h, step, thick, anti=False):
    y, x = np.mgrid[0:h, 0:w]
    xx = (w - 1 - x) if anti else x
    return ((xx + 4 * w - y) % step) < thick


def wide_steps(w, h, run, length):
    y, x = np.mgrid[0:h, 0:w]
    return (x >= run * y) & (x < run * y + length)


def noise(rng, w, h, density):
    return rng.random((h, w)) < density / 100.0


def streaks(rng, w, h, density):
    m = np.zeros((h, w), bool)
    m[0] = rng.random(w) < density / 100.0
    for y in range(1, h):
        fresh = rng.random(w) < density / 100.0
        m[y] = np.where(rng.random(w) < 0.85, m[y - 1], fresh)
    return m


def scene(rng, w, h):
    """A wavy, broken laser line a few pixels thick, boxes and specks."""
    m = np.zeros((h, w), bool)
    for x in range(w):
        if (x // 37) % 9 == 4:
            continue
        c = int(h * 0.75 + 0.1 * h * np.sin(x / 53.0))
        m[c:c + 2 + (x // 61) % 5, x] = True
    for _ in range(60):
        x0, y0 = rng.integers(0, w), rng.integers(0, h)
        m[y0:y0 + rng.integers(1, 31), x0:x0 + rng.integers(1, 41)] = True
    m[rng.integers(0, h, 800), rng.integers(0, w, 800)] = True
    return m


def comparison_set():
    """(name, mask) pairs; names sort in generation order."""
    rng = np.random.default_rng(20260613)
    out = []

    def add(name, m):
        out.append((f"{len(out):04d}-{name}", np.ascontiguousarray(m, dtype=bool)))

    for w, h in [(1, 1), (1, 2), (2, 1), (2, 2), (3, 3), (1640, 1), (1, 1232),
                 (640, 480), (1640, 1232)]:
        add(f"all-{w}x{h}", np.ones((h, w), bool))
        add(f"none-{w}x{h}", np.zeros((h, w), bool))
    for w, h in [(1, 1), (3, 3), (40, 30), (1640, 2), (1639, 3)]:
        for cell in (1, 2, 3):
            for phase in (0, 1):
                add(f"checker{cell}p{phase}-{w}x{h}", checkerboard(w, h, cell, phase))
    for w, h in [(2, 2), (9, 5), (64, 40), (1640, 50)]:
        for tooth, gap in [(1, 1), (2, 1), (5, 2)]:
            for down in (True, False):
                for diag in (False, True):
                    m = comb(w, h, tooth, gap, down, diag)
                    add(f"comb{tooth}-{gap}{'d' if down else 'u'}{'x' if diag else ''}-{w}x{h}", m)
                    add(f"combm{tooth}-{gap}{'d' if down else 'u'}{'x' if diag else ''}-{w}x{h}",
                        m[:, ::-1])
    for w, h in [(41, 20), (1640, 12)]:
        add(f"ladder-down-{w}x{h}", ladder(w, h, lambda i: i))
        add(f"ladder-up-{w}x{h}", ladder(w, h, lambda i: h - 1 - i % h))
        add(f"ladder-mix-{w}x{h}", ladder(w, h, lambda i: i * 7 + i // 3))
    for w, h in [(1, 1), (5, 5), (16, 9), (101, 77), (640, 480), (1640, 1232)]:
        for arm, gap in [(1, 1), (2, 1), (3, 2)]:
            add(f"spiral{arm}-{gap}-{w}x{h}", spiral(w, h, arm, gap))
            add(f"twinspiral{arm}-{gap}-{w}x{h}", twin_spiral(w, h, arm, gap))
    for w, h in [(1, 1), (1, 9), (9, 1), (2, 2), (7, 5), (300, 200), (1640, 4)]:
        add(f"borderdots-{w}x{h}", border_dots(w, h))
        add(f"corners-{w}x{h}", corners(w, h))
    add("corners-1640x1232", corners(1640, 1232))
    for w, h in [(3, 3), (50, 50), (1640, 24)]:
        for step, thick in [(w + h, 1), (2, 1), (3, 1), (4, 2), (5, 2)]:
            for anti in (False, True):
                add(f"stairs{step}-{thick}{'a' if anti else ''}-{w}x{h}",
                    staircase(w, h, step, thick, anti))
    for run, length in [(2, 2), (2, 3), (1, 1), (1, 2)]:
        add(f"widesteps{run}-{length}-1640x820", wide_steps(1640, 820, run, length))
    for w, h in [(1, 1), (4, 4), (21, 21), (300, 200), (1640, 1232)]:
        for gap in (1, 2):
            for bridges in (False, True):
                add(f"rings{gap}{'b' if bridges else ''}-{w}x{h}", rings(w, h, gap, bridges))
    for density in range(0, 101, 5):
        add(f"noise{density}-64x48", noise(rng, 64, 48, density))
        add(f"streaks{density}-160x40", streaks(rng, 160, 40, density))
    for w, h in [(1640, 3), (1000, 7), (777, 13), (123, 45), (17, 300)]:
        for density in (3, 30, 60, 97):
            add(f"noise{density}-{w}x{h}", noise(rng, w, h, density))
            add(f"streaks{density}-{w}x{h}", streaks(rng, w, h, density))
    for i, (w, h) in enumerate([(640, 480), (1640, 1232), (1280, 720), (320, 240)]):
        add(f"scene{i}-{w}x{h}", scene(rng, w, h))
    # More blobs than the app keeps: must be flagged, not truncated quietly.
    add("noise50-1640x1232", noise(rng, 1640, 1232, 50))
    add("checker1-1640x40", checkerboard(1640, 40, 1))
    return out


def to_grey(rng, m):
    """Laser pixels 128..255, background 0..127, crowding the threshold."""
    h, w = m.shape
    on = np.where(rng.random((h, w)) < 0.5, 128, rng.integers(128, 256, (h, w)))
    off = np.where(rng.random((h, w)) < 0.5, 127, rng.integers(0, 128, (h, w)))
    return np.where(m, on, off).astype(np.uint8)


# -------------------------------------------------------------- comparison


def opencv_blobs(mask, connectivity, top):
    n, _, stats, cents = cv2.connectedComponentsWithStats(
        mask.astype(np.uint8), connectivity=connectivity, ltype=cv2.CV_32S)
    blobs = []
    for i in range(1, n):  # label 0 is the background
        l, t, w, h, a = (int(v) for v in stats[i])
        blobs.append(((a, l, t + top, w, h), (float(cents[i][0]), float(cents[i][1]) + top)))
    return blobs


def app_blobs(line):
    return [((b["area"], b["left"], b["top"], b["width"], b["height"]), (b["cx"], b["cy"]))
            for b in line["blobs"]]


def close(a, b):
    return abs(a[0] - b[0]) <= TOL and abs(a[1] - b[1]) <= TOL


def match(got, want, subset):
    """None when `got` equals `want` as multisets (or, with `subset`, is
    contained in it), else a message naming the first difference."""
    pool = defaultdict(list)
    for key, c in want:
        pool[key].append(c)
    for key, c in sorted(got):
        cands = pool.get(key, [])
        j = next((j for j, w in enumerate(cands) if close(w, c)), None)
        if j is None:
            near = f" (OpenCV centroids for this box: {cands[:3]})" if cands else ""
            return f"app blob {key} centroid {c} not in OpenCV's{near}"
        cands.pop(j)
    if not subset:
        left = [(k, c) for k, cs in pool.items() for c in cs]
        if left:
            return f"{len(left)} OpenCV blobs missing, e.g. {sorted(left)[0]}"
    return None


def find_binary():
    if len(sys.argv) > 1:
        return sys.argv[1]
    if os.environ.get("LASERLINE_BIN"):
        return os.environ["LASERLINE_BIN"]
    cands = [os.path.join(ROOT, "target", p, "laserline") for p in ("release", "debug")]
    cands = [c for c in cands if os.path.isfile(c)]
    if not cands:
        sys.exit("opencv-compare: no laserline binary; build it (cargo build -p laserline) "
                 "or pass its path / set LASERLINE_BIN")
    return max(cands, key=os.path.getmtime)


def main():
    binary = find_binary()
    images = comparison_set()
    rng = np.random.default_rng(7)
    passed = failed = blobs_compared = overflow_frames = refused = 0
    with tempfile.TemporaryDirectory(prefix="laserline-opencv-") as tmp:
        grey = {}
        for i, (name, m) in enumerate(images):
            g = to_grey(rng, m)
            # Alternate the two grey formats the app reads.
            fname = f"{name}.{'pgm' if i % 2 == 0 else 'png'}"
            # One folder per frame size: a replay is one camera, and a frame
            # of another size than the ones before it is an error.
            sub = os.path.join(tmp, f"{g.shape[1]}x{g.shape[0]}")
            os.makedirs(sub, exist_ok=True)
            if not cv2.imwrite(os.path.join(sub, fname), g):
                sys.exit(f"opencv-compare: cannot write {fname}")
            grey[fname] = g
        print(f"opencv-compare: {len(images)} images, binary {binary}", file=sys.stderr)
        for stripe, min_area, max_area in RUNS:
            for conn in (4, 8):
                # --smooth 1 --ridge 0: the scores are the pixels as they
                # are, which is what OpenCV labels; the smoothing and ridge
                # stages are checked against a plain reference in
                # tests/tests/oracle.rs.
                cmd = [binary, "replay", "--blobs", "--stripe", stripe, "--channel", "luma",
                       "--smooth", "1", "--ridge", "0",
                       "--threshold", str(THRESHOLD), "--min-area", str(min_area),
                       "--max-area", str(max_area), "--connectivity", str(conn)]
                lines = {}
                returncode, stderr = 0, ""
                for sub in sorted(os.listdir(tmp)):
                    p = subprocess.run(cmd + [os.path.join(tmp, sub)], capture_output=True, text=True)
                    returncode = max(returncode, p.returncode)
                    stderr += p.stderr
                    for raw in p.stdout.splitlines():
                        d = json.loads(raw)
                        lines[d["frame"]] = d
                refusals = sum(1 for f, g in grey.items()
                               if min_area > np.floor(np.float32(max_area)
                                                      * np.diff(stripe_rows(stripe, g.shape[0]))[0]
                                                      * g.shape[1]))
                # Exit 1 exactly when some frame was refused, 0 otherwise.
                if returncode != (1 if refusals else 0):
                    print(f"FAIL {' '.join(cmd[1:])}: exit {returncode}, "
                          f"{refusals} refusals expected: {stderr.strip()[-500:]}")
                    failed += 1
                for fname, g in grey.items():
                    what = f"{fname} --connectivity {conn} --stripe {stripe}"
                    top, bottom = stripe_rows(stripe, g.shape[0])
                    max_px = int(np.floor(np.float32(max_area) * (bottom - top) * g.shape[1]))
                    line = lines.get(fname)
                    if min_area > max_px:
                        # The app must refuse the frame, naming file and flag.
                        if line is None and f"{fname}: min-area" in stderr:
                            passed += 1
                            refused += 1
                        else:
                            print(f"FAIL {what}: min-area {min_area} > {max_px} not refused")
                            failed += 1
                        continue
                    if line is None or line.get("blobs") is None:
                        print(f"FAIL {what}: no JSON line with blobs")
                        failed += 1
                        continue
                    if line["stripe"] != [top, bottom]:
                        print(f"FAIL {what}: stripe {line['stripe']}, expected {[top, bottom]}")
                        failed += 1
                        continue
                    mask = g[top:bottom] > THRESHOLD
                    want = [b for b in opencv_blobs(mask, conn, top)
                            if min_area <= b[0][0] <= max_px]
                    got = app_blobs(line)
                    if len(want) > APP_MAX_BLOBS:
                        overflow_frames += 1
                        err = None
                        if not line["overflow"] or line["decision"] != "stop":
                            err = (f"{len(want)} blobs but overflow={line['overflow']} "
                                   f"decision={line['decision']}")
                        elif len(got) != APP_MAX_BLOBS:
                            err = f"overflowed with {len(got)} blobs listed"
                        else:
                            err = match(got, want, subset=True)
                    elif line["overflow"]:
                        err = f"overflow flagged with only {len(want)} blobs"
                    else:
                        err = match(got, want, subset=False)
                    if err:
                        print(f"FAIL {what}: {err}")
                        failed += 1
                    else:
                        passed += 1
                        blobs_compared += len(got)
    print(f"opencv-compare: {len(images)} images x {2 * len(RUNS)} runs, {blobs_compared} blobs "
          f"compared, {overflow_frames} frames over the app's {APP_MAX_BLOBS} blobs (flagged), "
          f"{refused} frames refused (min-area above the max-area of a tiny stripe)",
          file=sys.stderr)
    print(f"opencv-compare: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
