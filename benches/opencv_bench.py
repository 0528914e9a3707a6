#!/usr/bin/env python3
"""Times OpenCV on the same frames as the kernel: one thread
(cv2.setNumThreads(1)), best of several passes, one JSON line.

Two timings per frame, both on the stripe only:
  * ``threshold_cc``: cv2.threshold on the pre-computed redness scores, then
    cv2.connectedComponentsWithStats (8-connected) - the issue's peer;
  * ``full``: the same plus computing the scores from the RGB stripe with
    OpenCV (R - max(G, B), saturating: cv2.max + cv2.subtract), which is the
    work the kernel does.

Frames: PPM/PNG files written by ``laserline-frames`` (the generator of the
criterion benches), e.g.

    cargo run --release -p laserline-benches --bin laserline-frames -- --out /tmp/f
    python3 benches/opencv_bench.py --stripe 0.70:0.90 --threshold 60 /tmp/f

``--threshold auto`` is not OpenCV's; give the kernel's fixed value (the
threshold does not change OpenCV's cost noticeably).

``--manifest FILE`` is how ``laserline-compare`` calls it: a JSON object
``{"width", "rows", "format": "rgb24"|"yuyv", "items": [{"scores", "stripe",
"threshold", "blobs"}]}`` naming raw files of the kernel's own score image of
each stripe and of the stripe's camera bytes, the threshold the kernel used
and the number of components it found. ``threshold_cc`` runs on the kernel's
scores (so both label the same mask, and ``blobs_match`` says whether OpenCV
found as many components); ``full`` starts from the camera bytes (for YUYV
with ``cvtColor(COLOR_YUV2RGB_YUYV)`` first).
"""
import argparse
import glob
import json
import os
import sys
import time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paths", nargs="*", help="image files or folders")
    ap.add_argument("--manifest", help="raw stripes and scores from laserline-compare")
    ap.add_argument("--stripe", default="0.70:0.90", help="rows as fractions A:B of the height")
    ap.add_argument("--threshold", type=int, default=60, help="score threshold (laser when score > N)")
    ap.add_argument("--passes", type=int, default=20, help="timed passes, best kept")
    a = ap.parse_args()
    try:
        import cv2
        import numpy as np
    except ImportError as e:
        print(f"opencv_bench: {e} (pip install opencv-python-headless numpy)", file=sys.stderr)
        return 2
    cv2.setNumThreads(1)

    def best(fn, items):
        for x in items:  # warm-up
            fn(x)
        b = float("inf")
        for _ in range(a.passes):
            t0 = time.perf_counter()
            for x in items:
                fn(x)
            b = min(b, time.perf_counter() - t0)
        return b / len(items) * 1e9

    if a.manifest:
        return manifest(a, cv2, np, best)
    if not a.paths:
        ap.error("give image paths or --manifest")
    files = []
    for p in a.paths:
        if os.path.isdir(p):
            files += sorted(f for f in glob.glob(os.path.join(p, "*")) if f.lower().endswith((".ppm", ".png", ".jpg", ".jpeg")))
        else:
            files.append(p)
    if not files:
        print("opencv_bench: no image files", file=sys.stderr)
        return 2
    try:
        sa, sb = (float(x) for x in a.stripe.split(":"))
        assert 0 <= sa < sb <= 1
    except Exception:
        print(f"opencv_bench: --stripe {a.stripe!r}: expected A:B with 0 <= A < B <= 1", file=sys.stderr)
        return 2
    stripes, scores = [], []
    for f in files:
        bgr = cv2.imread(f, cv2.IMREAD_COLOR)
        if bgr is None:
            print(f"opencv_bench: {f}: cannot decode", file=sys.stderr)
            return 2
        h = bgr.shape[0]
        # Same rounding as laserline's Span::from_fractions.
        top = min(int(round(sa * h)), h - 1)
        bottom = max(min(int(round(sb * h)), h), top + 1)
        s = np.ascontiguousarray(bgr[top:bottom])
        stripes.append(s)
        b, g, r = cv2.split(s)
        scores.append(cv2.subtract(r, cv2.max(g, b)))
    t = a.threshold

    def threshold_cc(score):
        _, mask = cv2.threshold(score, t, 255, cv2.THRESH_BINARY)
        return cv2.connectedComponentsWithStats(mask, connectivity=8)

    def full(stripe):
        b, g, r = cv2.split(stripe)
        return threshold_cc(cv2.subtract(r, cv2.max(g, b)))

    n_cc = best(threshold_cc, scores)
    n_full = best(full, stripes)
    blobs = int(np.mean([threshold_cc(s)[0] - 1 for s in scores]))
    print(json.dumps({
        "peer": "opencv", "version": cv2.__version__, "threads": cv2.getNumThreads(),
        "frames": len(files), "width": stripes[0].shape[1], "stripe_rows": stripes[0].shape[0],
        "threshold": t, "blobs_mean": blobs,
        "threshold_cc_ns_per_frame": round(n_cc, 1), "full_ns_per_frame": round(n_full, 1),
    }))
    return 0


def manifest(a, cv2, np, best) -> int:
    with open(a.manifest) as f:
        m = json.load(f)
    w, rows, fmt = m["width"], m["rows"], m["format"]
    items = []
    for it in m["items"]:
        scores = np.fromfile(it["scores"], dtype=np.uint8).reshape(rows, w)
        raw = np.fromfile(it["stripe"], dtype=np.uint8)
        stripe = raw.reshape(rows, w, 3) if fmt == "rgb24" else raw.reshape(rows, w, 2)
        items.append((scores, stripe, int(it["threshold"]), int(it["blobs"])))

    def threshold_cc(x):
        score, _, t, _ = x
        _, mask = cv2.threshold(score, t, 255, cv2.THRESH_BINARY)
        return cv2.connectedComponentsWithStats(mask, connectivity=8)

    def full(x):
        _, stripe, t, _ = x
        rgb = stripe if fmt == "rgb24" else cv2.cvtColor(stripe, cv2.COLOR_YUV2RGB_YUYV)
        r, g, b = cv2.split(rgb)
        score = cv2.subtract(r, cv2.max(g, b))
        _, mask = cv2.threshold(score, t, 255, cv2.THRESH_BINARY)
        return cv2.connectedComponentsWithStats(mask, connectivity=8)

    counts = [threshold_cc(x)[0] - 1 for x in items]
    print(json.dumps({
        "peer": "opencv", "version": cv2.__version__, "threads": cv2.getNumThreads(),
        "frames": len(items), "width": w, "stripe_rows": rows, "format": fmt,
        "blobs": counts, "blobs_match": counts == [x[3] for x in items],
        "threshold_cc_ns_per_frame": round(best(threshold_cc, items), 1),
        "full_ns_per_frame": round(best(full, items), 1),
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
