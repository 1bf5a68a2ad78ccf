#!/usr/bin/python3
"""What sampling a frame onto a texel grid and back costs (offline study, docs/cells.md).

Samples a colour frame (binary PPM, e.g. `ffmpeg -i 000040.png f.ppm`) onto a rotated square
grid of spacing s pixels, renders the grid back at the pixel centres, and prints the mean
absolute error (0-255, RGB) over the object's pixels (brighter than --background), for bilinear
and Catmull-Rom cubic filters in both directions. The grid stands for a chart of texels shared
across triangle edges; one cell per triangle cannot filter across its edges.
Run with Debian's /usr/bin/python3 (python3-numpy).
"""
import argparse
import json

import numpy as np


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(maxsplit=4)
    if parts[0] != b"P6" or int(parts[3]) != 255:
        raise SystemExit(f"{path}: not an 8-bit binary PPM (P6)")
    w, h = int(parts[1]), int(parts[2])
    return np.frombuffer(parts[4], np.uint8)[: w * h * 3].reshape(h, w, 3).astype(np.float64)


def bilinear(img, x, y):
    x0 = np.clip(np.floor(x).astype(int), 0, img.shape[1] - 2)
    y0 = np.clip(np.floor(y).astype(int), 0, img.shape[0] - 2)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    top = img[y0, x0] * (1 - fx) + img[y0, x0 + 1] * fx
    bottom = img[y0 + 1, x0] * (1 - fx) + img[y0 + 1, x0 + 1] * fx
    return top * (1 - fy) + bottom * fy


def catmull_rom(t):
    t = np.abs(t)
    return np.where(t < 1, 1.5 * t**3 - 2.5 * t**2 + 1, np.where(t < 2, -0.5 * t**3 + 2.5 * t**2 - 4 * t + 2, 0))


def cubic(img, x, y):
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    out = 0.0
    for j in range(-1, 3):
        wy = catmull_rom(y - (y0 + j))
        for i in range(-1, 3):
            wx = catmull_rom(x - (x0 + i))
            px = img[np.clip(y0 + j, 0, img.shape[0] - 1), np.clip(x0 + i, 0, img.shape[1] - 1)]
            out = out + px * (wx * wy)[..., None]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("frame", help="binary PPM of one colour frame")
    ap.add_argument("--spacing", default="1,0.85,0.7,0.5", help="texel spacings in pixels, comma-separated")
    ap.add_argument("--angle", type=float, default=0.3, help="grid rotation, radians")
    ap.add_argument("--background", type=float, default=12, help="object pixels are brighter than this")
    a = ap.parse_args()
    img = read_ppm(a.frame)
    py, px = np.nonzero(img.max(axis=2) > a.background)
    if py.size == 0:
        raise SystemExit(f"{a.frame}: no pixel brighter than {a.background}")
    cx, cy = (px.min() + px.max()) / 2, (py.min() + py.max()) / 2
    radius = np.hypot(px.max() - px.min(), py.max() - py.min()) / 2 + 4
    c, s_ = np.cos(a.angle), np.sin(a.angle)
    u, v = c * (px - cx) + s_ * (py - cy), -s_ * (px - cx) + c * (py - cy)
    for s in [float(x) for x in a.spacing.split(",")]:
        n = int(2 * radius / s) + 4
        axis = (np.arange(n) - n / 2) * s + 0.37 * s  # an offset that is no fraction of a pixel
        A, B = np.meshgrid(axis, axis)
        gx, gy = cx + c * A - s_ * B, cy + s_ * A + c * B
        gi, gj = (u - 0.37 * s) / s + n / 2, (v - 0.37 * s) / s + n / 2
        row = {"spacing_px": s, "texels_per_px2": round(1 / (s * s), 2)}
        for name, there, back in (("bilinear", bilinear, bilinear), ("cubic", cubic, cubic)):
            rec = np.clip(back(there(img, gx, gy), gi, gj), 0, 255)
            row[f"mae_{name}"] = round(float(np.abs(rec - img[py, px]).mean()), 3)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
