#!/usr/bin/env python3
"""Smoothness of line types in SVG plotter output: turning per length and mean stroke length.

For each model and line type, renders `inkshade render MODEL --lines --line-types TYPE
--svg-plotter --size 1024 --yaw 30 --pitch 10 -o OUT.svg` (exact hidden-line removal, centre
lines merged for a plotter) and measures the visible paths of the SVG:

- turning: the sum of the absolute turning angles at the interior points of every path (and at
  every point of a closed path), in radians per 100 px of path length;
- mean stroke length: total path length over the number of paths, in pixels.

Usage: scripts/line_smoothness.py INKSHADE_BINARY MODEL... (types: silhouette and contour).
"""

import math
import os
import re
import subprocess
import sys
import tempfile

NUM = re.compile(r"[ML]\s*(-?[\d.]+(?:e-?\d+)?)\s+(-?[\d.]+(?:e-?\d+)?)")


def paths(svg_text):
    """Visible centre-line paths as (points, closed)."""
    out = []
    for m in re.finditer(r"<path([^>]*)>", svg_text):
        attrs = m.group(1)
        if 'class="visible"' not in attrs:
            continue
        d = re.search(r'\sd="([^"]*)"', attrs)
        if not d:
            continue
        data = d.group(1)
        pts = [(float(x), float(y)) for x, y in NUM.findall(data)]
        if len(pts) >= 2:
            out.append((pts, data.rstrip().endswith("Z")))
    return out


def measure(polylines):
    total_len = 0.0
    total_turn = 0.0
    for pts, closed in polylines:
        seq = pts + [pts[0]] if closed else pts
        segs = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(seq, seq[1:])]
        segs = [s for s in segs if math.hypot(*s) > 1e-9]
        total_len += sum(math.hypot(*s) for s in segs)
        pairs = list(zip(segs, segs[1:]))
        if closed and len(segs) > 2:
            pairs.append((segs[-1], segs[0]))
        for (ax, ay), (bx, by) in pairs:
            total_turn += abs(math.atan2(ax * by - ay * bx, ax * bx + ay * by))
    n = len(polylines)
    turn = 100.0 * total_turn / total_len if total_len > 0 else 0.0
    mean = total_len / n if n else 0.0
    return turn, mean, n


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    exe, models = sys.argv[1], sys.argv[2:]
    print("| model | type | paths | turning (rad / 100 px) | mean stroke length (px) |")
    print("| --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        for model in models:
            for kind in ["silhouette", "contour"]:
                out = os.path.join(tmp, f"{kind}.svg")
                subprocess.run(
                    [exe, "render", model, "--lines", "--line-types", kind, "--svg-plotter",
                     "--size", "1024", "--yaw", "30", "--pitch", "10", "-o", out],
                    check=True, stdout=subprocess.DEVNULL)
                with open(out, encoding="utf-8") as f:
                    turn, mean, n = measure(paths(f.read()))
                print(f"| {os.path.basename(model)} | {kind} | {n} | {turn:.1f} | {mean:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
