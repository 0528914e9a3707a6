#!/usr/bin/env python3
"""Writes the seed corpus of every fuzz target (small simulated frames and
hand-made edge cases; never copies of the real photographs).

Run from fuzz/: `python3 corpus/make_seeds.py`. The layouts are documented in
corpus/README.md and at the top of each target. JPEG seeds need ImageMagick's
`convert`; without it they are skipped (the checked-in ones stay).
"""
import os
import shutil
import struct
import subprocess
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def put(target, name, data):
    d = os.path.join(HERE, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(bytes(data))


# ---- simulated frames ---------------------------------------------------
GRAY, RGB, BGR, RGBA, BGRA, YUYV, UYVY = range(7)
RED, REDNESS, LUMA, CR = range(4)


def floor_pixel(x, y):
    """A beige, slightly textured floor (RGB)."""
    n = (x * 37 + y * 91) % 23
    return (150 + n, 130 + n, 105 + n)


def laser_frame(w, h, line_row, gap=None, noise=False):
    """RGB rows: a floor with a red line at `line_row`, bent up over `gap`
    columns (an obstacle nearer the robot)."""
    rows = []
    for y in range(h):
        row = []
        for x in range(w):
            r, g, b = floor_pixel(x, y)
            ly = line_row
            if gap and gap[0] <= x < gap[1]:
                ly = line_row - 3
            if y == ly or (y == ly + 1 and x % 3 == 0):
                r, g, b = 250, 60, 70
            if noise and (x * 7 + y * 13) % 5 == 0:
                r, g, b = 255, 0, 0
            row.append((r, g, b))
        rows.append(row)
    return rows


def encode(rows, fmt):
    out = []
    for row in rows:
        if fmt == GRAY:
            out += [(77 * r + 150 * g + 29 * b) >> 8 for r, g, b in row]
        elif fmt in (RGB, BGR, RGBA, BGRA):
            for r, g, b in row:
                px = [r, g, b] if fmt in (RGB, RGBA) else [b, g, r]
                out += px + ([255] if fmt in (RGBA, BGRA) else [])
        else:
            if len(row) % 2:
                row = row + [row[-1]]
            for i in range(0, len(row), 2):
                yuv = []
                for r, g, b in row[i : i + 2]:
                    y = 0.299 * r + 0.587 * g + 0.114 * b
                    yuv.append((y, 128 + (b - y) / 1.772, 128 + (r - y) / 1.402))
                y0, y1 = yuv[0][0], yuv[1][0]
                u = (yuv[0][1] + yuv[1][1]) / 2
                v = (yuv[0][2] + yuv[1][2]) / 2
                c = lambda t: max(0, min(255, int(round(t))))
                q = [c(y0), c(u), c(y1), c(v)]
                out += q if fmt == YUYV else [q[1], q[0], q[3], q[2]]
    return out


def pad_rows(data, row_bytes, extra):
    if row_bytes == 0 or extra == 0:
        return list(data)
    out = []
    for i in range(0, len(data), row_bytes):
        out += data[i : i + row_bytes] + [0xAA] * extra
    return out


def row_bytes(fmt, w):
    return {GRAY: w, RGB: 3 * w, BGR: 3 * w, RGBA: 4 * w, BGRA: 4 * w}.get(fmt, 4 * ((w + 1) // 2))


# ---- kernel_vs_reference ------------------------------------------------
def kvr(name, fmt, ch, w, h, st, sb, cl, cr, t, mode, mina, maxa, extra, frames):
    hdr = [fmt, ch, w, h, st, sb, cl, cr, t, mode, mina, maxa, extra]
    body = []
    for f in frames:
        body += pad_rows(f, row_bytes(fmt, w), extra)
    put("kernel_vs_reference", name, hdr + body)


def kvr_seeds():
    f = laser_frame(32, 16, 11)
    kvr("gray_line", GRAY, LUMA, 32, 16, 8, 14, 10, 22, 120, 0, 1, 200, 0, [encode(f, GRAY)])
    f = laser_frame(24, 12, 8, gap=(9, 15))
    kvr("rgb_obstacle_auto", RGB, REDNESS, 24, 12, 4, 12, 7, 17, 0, 1 | 8, 2, 200, 0, [encode(f, RGB)])
    kvr("bgr_red_fixed", BGR, RED, 24, 12, 2, 12, 0, 24, 200, 0, 1, 200, 2, [encode(f, BGR)])
    f = laser_frame(7, 9, 5)
    kvr("yuyv_odd_cr", YUYV, CR, 7, 9, 0, 9, 2, 5, 40, 0, 1, 200, 0, [encode(f, YUYV)])
    kvr("uyvy_width1", UYVY, REDNESS, 1, 9, 3, 8, 0, 1, 10, 0, 1, 200, 1, [encode(laser_frame(1, 9, 5), UYVY)])
    f = laser_frame(40, 10, 6, noise=True)
    kvr("bgra_noise_small_caps", BGRA, REDNESS, 40, 10, 1, 10, 0, 40, 30, 0x80, 1, 200, 0, [encode(f, BGRA)])
    kvr("rgba_noise_full_caps", RGBA, REDNESS, 40, 10, 1, 10, 0, 40, 30, 0, 1, 200, 0, [encode(f, RGBA)])
    on = laser_frame(16, 8, 5)
    off = [[floor_pixel(x, y) for x in range(16)] for y in range(8)]
    kvr("rgb_laser_off", RGB, REDNESS, 16, 8, 2, 8, 4, 12, 20, 4, 1, 200, 0, [encode(on, RGB), encode(off, RGB)])
    kvr("gray_push_rows_stride", GRAY, LUMA, 16, 8, 3, 7, 0, 16, 100, 16, 1, 200, 3, [encode(on, GRAY)])
    diag = [[(255, 0, 0) if x == y or x == 7 - y else (0, 0, 0) for x in range(8)] for y in range(8)]
    kvr("four_connected_diagonals", RGB, RED, 8, 8, 0, 8, 0, 8, 100, 2, 1, 200, 0, [encode(diag, RGB)])
    frames = [encode(laser_frame(20, 10, 6 + k), RGB) for k in range(3)]
    kvr("auto_stream_3_frames", RGB, REDNESS, 20, 10, 3, 10, 5, 15, 0, 1 | (2 << 5), 1, 200, 0, frames)
    g = encode(laser_frame(8, 4, 2), GRAY)
    # Invalid configurations: each must be refused, naming the field.
    kvr("bad_width0", GRAY, LUMA, 0, 4, 0, 4, 0, 1, 9, 0, 1, 200, 0, [g])
    kvr("bad_width_over_capacity", GRAY, LUMA, 79, 4, 0, 4, 0, 8, 9, 0, 1, 200, 0, [g])
    kvr("bad_stripe_reversed", GRAY, LUMA, 8, 4, 3, 1, 0, 8, 9, 0, 1, 200, 0, [g])
    kvr("bad_stripe_below", GRAY, LUMA, 8, 4, 0, 5, 0, 8, 9, 0, 1, 200, 0, [g])
    kvr("bad_corridor_outside", GRAY, LUMA, 8, 4, 0, 4, 4, 9, 9, 0, 1, 200, 0, [g])
    kvr("bad_channel_cr_rgb", RGB, CR, 8, 4, 0, 4, 0, 8, 9, 0, 1, 200, 0, [encode(laser_frame(8, 4, 2), RGB)])
    kvr("bad_max_area_nan", GRAY, LUMA, 8, 4, 0, 4, 0, 8, 9, 0, 1, 255, 0, [g])
    kvr("bad_max_area_negative", GRAY, LUMA, 8, 4, 0, 4, 0, 8, 9, 0, 1, 253, 0, [g])
    kvr("bad_min_area_huge", GRAY, LUMA, 8, 4, 0, 4, 0, 8, 9, 0, 251, 200, 0, [g])


# ---- frame_bytes --------------------------------------------------------
def fb(name, fmt, ch, w, h, fa, fbb, delta, t, mode, data):
    hdr = [fmt, ch] + list(struct.pack("<HH", w, h)) + [fa, fbb, delta & 0xFF, t, mode]
    put("frame_bytes", name, hdr + list(data))


def fb_seeds():
    for fmt, nm in [(GRAY, "gray"), (RGB, "rgb"), (BGR, "bgr"), (RGBA, "rgba"), (BGRA, "bgra"), (YUYV, "yuyv"), (UYVY, "uyvy")]:
        for w in (1, 3, 5):
            f = encode(laser_frame(w, 6, 3), fmt)
            fb(f"{nm}_w{w}", fmt, REDNESS if fmt else LUMA, w, 6, 0, 255, 0, 40, 0, f)
        w, h = 9, 6
        rb = row_bytes(fmt, w)
        f = pad_rows(encode(laser_frame(w, h, 3), fmt), rb, 3)
        fb(f"{nm}_stride_plus3", fmt, RED if fmt else LUMA, w, h, 0, 255, 3, 60, 2, f)
        fb(f"{nm}_truncated_last_row", fmt, LUMA, w, h, 0, 255, 3, 60, 0, f[: (rb + 3) * (h - 1) + rb - 1])
        fb(f"{nm}_stride_short", fmt, LUMA, w, h, 0, 255, -1, 60, 0, f)
    # Tall narrow frames, bytes cycled: the u32 overflow of the line profile
    # (6000 rows overflowed it once; a stripe now takes at most 4096 rows,
    # and 4096 saturated rows must not overflow).
    fb("gray_tall_6000_saturated", GRAY, LUMA, 1, 6000, 0, 255, 0, 0, 1, [255])
    fb("gray_tall_4096_saturated", GRAY, LUMA, 1, 4096, 0, 255, 0, 0, 1, [255])
    fb("yuyv_tall_odd", YUYV, CR, 3, 4000, 0, 255, 0, 0, 1 | 2, [200, 90, 200, 250])
    fb("rgb_laser_off_auto", RGB, REDNESS, 12, 8, 64, 230, 0, 255, 4 | 2, encode(laser_frame(12, 8, 5), RGB))
    fb("height_max", GRAY, LUMA, 2, 65535, 0, 255, 0, 9, 1, [1, 2, 3])
    fb("width_over_capacity", GRAY, LUMA, 599, 2, 0, 255, 0, 9, 0, [0] * 1200)
    # Row protocol scripts: (op, arg) pairs; 0xff = finish.
    fb("protocol_in_order", GRAY, LUMA, 6, 8, 64, 230, 0, 9, 8, [0, 2] * 8 + [0xFF, 0] + [1, 2] + [0, 2] * 6 + [0xFF, 0])
    fb("protocol_out_of_order", RGB, RED, 5, 8, 0, 255, 0, 9, 8, [0, 2, 2, 1, 2, 4, 3, 9, 1, 0, 0, 0, 0xFF, 0, 0, 2, 0xFF, 1])


# ---- labeler_runs -------------------------------------------------------
def lr(name, width, flags, mina, maxa, y0, rows):
    out = [width, flags, mina, maxa] + list(struct.pack("<H", y0))
    for step, runs in rows:
        out += [step, len(runs)]
        for gap, ln in runs:
            out += [gap, ln]
    put("labeler_runs", name, out)


def lr_seeds():
    lr("u_shape", 8, 1, 0, 0, 0, [(0, [(0, 1), (1, 1), (1, 1)]), (1, [(0, 1), (1, 1), (1, 1)]), (1, [(0, 5)])])
    lr("diagonal_eight", 8, 0, 0, 0, 10, [(0, [(0, 1)]), (1, [(1, 1)]), (1, [(2, 1)]), (1, [(3, 1)])])
    lr("near_row_max", 16, 0, 0, 0, 65533, [(0, [(0, 2)]), (1, [(1, 2)]), (1, [(0, 3)]), (0, [(0, 3)])])
    lr("too_many_runs_small", 64, 2, 0, 0, 0, [(0, [(5, 5)] * 5), (1, [(1, 1)] * 4)])
    lr("rows_go_back", 12, 0, 1, 50, 100, [(0, [(0, 4)]), (203, [(1, 1)]), (2, [(0, 12)]), (0, [(0, 1)])])
    lr("touching_and_overlap", 10, 0, 0, 0, 0, [(0, [(0, 2), (0, 2)]), (1, [(0, 3), (255, 2)]), (1, [(0, 0)])])
    lr("beyond_width", 6, 0, 0, 0, 0, [(0, [(4, 3)]), (1, [(0, 6)])])
    lr("many_blobs_small_caps", 20, 2, 0, 0, 0, [(2, [(0, 1), (2, 1), (2, 1)]) for _ in range(12)])


# ---- app_parsers --------------------------------------------------------
def png(w, h, ctype, depth, raw_rows, plte=None):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    raw = b"".join(b"\0" + bytes(r) for r in raw_rows)
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, ctype, 0, 0, 0))
    if plte:
        out += chunk(b"PLTE", bytes(plte))
    return out + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def app_seeds():
    for i, s in enumerate(["0.70:0.90", "0.9:0.7", "1:0", "nan:1", "-0:1e-40\0abc", "auto", "255", "cr", "0:1\0" + "x" * 300, ":", "0.5:0.5000001\0ab"]):
        put("app_parsers", f"value_{i}", b"\x00" + s.encode())
    # Command lines: width, height (u16 LE, width x3), format bit, then
    # flag-index byte \0 value \0 ...
    def cl(name, w, h, fmt, pairs):
        toks = []
        for k, v in pairs:
            toks += [bytes([k]), v.encode()]
        put("app_parsers", name, b"\x01" + struct.pack("<HH", w, h) + bytes([fmt]) + b"\0".join(toks))

    cl("cmd_defaults", 213, 480, 0, [(7, "")])
    cl("cmd_negative_area", 100, 50, 0, [(4, "-5")])
    cl("cmd_stripe_reversed", 100, 50, 0, [(0, "0.9:0.7")])
    cl("cmd_corridor_outside", 100, 50, 0, [(1, "0.5:1.5")])
    cl("cmd_cr_on_rgb", 100, 50, 0, [(2, "cr"), (3, "40")])
    cl("cmd_tiny_frame", 1, 1, 1, [(2, "luma"), (4, "1"), (5, "1.0"), (6, "4")])
    cl("cmd_huge_min_area", 30, 20, 1, [(2, "luma"), (4, "99999999999"), (5, "0.000001")])
    cl("cmd_wide", 22000, 1, 0, [(4, "0")])
    # Images.
    rgb = [[v for x in range(8) for v in floor_pixel(x, y)] for y in range(4)]
    p = png(8, 4, 2, 8, rgb)
    put("app_parsers", "png_rgb_8x4", b"\x02" + p)
    put("app_parsers", "png_truncated", b"\x02" + p[: len(p) // 2])
    put("app_parsers", "png_1x1", b"\x02" + png(1, 1, 0, 8, [[200]]))
    put("app_parsers", "png_grey16", b"\x02" + png(3, 2, 0, 16, [[1, 2, 3, 4, 5, 6]] * 2))
    put("app_parsers", "png_palette", b"\x02" + png(4, 2, 3, 8, [[0, 1, 2, 1]] * 2, plte=[250, 60, 70, 150, 130, 105, 0, 0, 0]))
    put("app_parsers", "png_rgba", b"\x02" + png(2, 2, 6, 8, [[255, 0, 0, 128, 0, 0, 0, 0]] * 2))
    hdr_only = png(100000, 1, 0, 8, [[0] * 8])
    put("app_parsers", "png_100000x1_header", b"\x02" + hdr_only[:33])
    put("app_parsers", "png_empty", b"\x02")
    put("app_parsers", "ppm_p6_4x2", b"\x02P6\n4 2\n255\n" + bytes(v for x in range(8) for v in floor_pixel(x, 0)))
    put("app_parsers", "pgm_p5_3x3", b"\x02P5 3 3 255 " + bytes(range(9)))
    put("app_parsers", "pgm_p2_ascii", b"\x02P2\n# c\n2 2\n15\n0 15\n7 3\n")
    put("app_parsers", "pgm_maxval_0", b"\x02P5 2 1 0 \x00\x00")
    put("app_parsers", "ppm_huge_header", b"\x02P6 65535 65535 255 \x00\x00\x00")
    if shutil.which("convert"):
        with tempfile.TemporaryDirectory() as d:
            ppm = os.path.join(d, "f.ppm")
            with open(ppm, "wb") as f:
                f.write(b"P6 16 8 255 " + bytes(v for y in range(8) for x in range(16) for v in laser_frame(16, 8, 5)[y][x]))
            for name, args in [("jpeg_16x8", []), ("jpeg_grey", ["-colorspace", "Gray"]), ("jpeg_progressive", ["-interlace", "Plane"])]:
                out = os.path.join(d, name + ".jpg")
                subprocess.run(["convert", ppm, "-quality", "80"] + args + [out], check=True)
                data = open(out, "rb").read()
                put("app_parsers", name, b"\x02" + data)
                if name == "jpeg_16x8":
                    n = len(data)
                    bad = bytearray(data)
                    for i in range(n // 2, n - 2):
                        bad[i] = (i * 151 + 7) & 0xFF
                    put("app_parsers", "jpeg_corrupt_body", b"\x02" + bytes(bad))
                    put("app_parsers", "jpeg_truncated", b"\x02" + data[: n * 2 // 3])


if __name__ == "__main__":
    kvr_seeds()
    fb_seeds()
    lr_seeds()
    app_seeds()
