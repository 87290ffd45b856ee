"""The SINCRO group's herdability maps, read back from their published figure.

stefanocovone/shepherding ships comparison_plot.png (commit 19508c6; the repository's head 85a1a84
has the same file) but not the arrays behind it (herdability_results/chi_*.npy). The figure is two
24 x 24 heatmaps (rows N = 2..25, columns sqrt(M) = 2..25) drawn by imshow with bilinear
interpolation and the jet colormap, so every cell's value can be read back from the pixels around
its centre through the colorbar. This script does that and writes their_map.json:

* ``chi``: the mean peak chi per cell, rows N = 2..25, columns sqrt(M) = 2..25 (None: hidden under
  the legend box, in the gathered corner of both panels);
* ``smallest_n``: per sqrt(M), the smallest N with chi >= 0.99 (their criterion; their grid has
  no N = 1, so 2 means "2 or fewer");
* ``smallest_n_fit``: a least-squares line N = a sqrt(M) + b through ``smallest_n`` where N > 2;
* ``near_level``: the cells read within 0.01 of 0.99 (below 0.995), where the reading cannot tell
  whether the cell passes, so the smallest N there may be one lower;
* ``fit_index`` and ``fit``: the 0.99 contour of ``chi`` fitted to a line the way their
  herdability_plot.py does (np.polyfit on the contour's vertices). Their script fits in the
  heatmap's *index* coordinates (imshow and contour without an extent: x = sqrt(M) - 2, y = N - 2),
  and its legend prints that fit. ``fit_index`` reproduces the legend (rule 0.84 x - 0.18; PPO
  0.70 x - 0.37 against the printed -0.46); ``fit`` is the same line in sqrt(M) and N:
  N = a sqrt(M) + b + 2 - 2a.

How a cell is read: along the column through the cell centres, each stretch between two centres
is linear in the value (bilinear interpolation in data space), so a least-squares line through its
unobstructed pixels, extrapolated to both ends, gives the two cell values; each cell's value is the
mean of its estimates from the stretches above and below. Pixels hidden by the contour line, the
fitted line or the legend do not decode to a colorbar colour (RGB distance > 12) and are skipped;
stretches flat at the top or bottom of the colorbar give 1.0 or its minimum.

With ``--ours`` (a herdability map of ours, herdability_<controller>.json) it also writes
``--compare`` (Markdown): per sqrt(M), our smallest N, theirs, and their cells' chi at our N and at
our N - 1. Where their chi at our N - 1 is far below 0.99, "ours <= theirs" does not hang on the
reading.

Usage (after fetching the repository):
  python experiments/sincro_reference/digitize.py PATH/comparison_plot.png \
      --out ros2_ws/src/shepherd_core/shepherd_core/studies/sincro_reference/their_map.json \
      --ours results/open_field/sincro_walls/herdability_policy.json \
      --compare experiments/sincro_reference/comparison_ppo.md
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import numpy as np

PNG_SHA256 = "1848e5553de44fb0df4b3c7bcf45bea403e254a34760327dcf3593bc27f6955f"
# Pixel geometry of that PNG (1200 x 500): each panel's axes frame spans 385 px for 24 cells; the
# frames' left edges are at x = 160 (rule) and 635 (PPO), their bottom at y = 445. The colorbar
# runs down column 1070 from y = 67 (chi 1.0) with a tick every 79 px per 0.2 (0.8 at y = 146).
PANELS = {"rule": 160, "ppo": 635}
BOTTOM, CELL, SIDE = 445, 385 / 24, 24
BAR_X, BAR_TOP, BAR_BOTTOM, PX_PER_UNIT = 1070, 67, 438, 395.0
MATCH = 12.0  # RGB distance within which a pixel is a colorbar colour
LEVEL = 0.99  # their contour level and criterion


def colorbar(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The colorbar as a lookup table: RGB (K, 3) and chi (K,) per pixel row."""
    rows = np.arange(BAR_TOP + 1, BAR_BOTTOM)
    return image[rows, BAR_X], 1.0 - (rows - BAR_TOP) / PX_PER_UNIT


def decode(pixels: np.ndarray, lut: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """chi (K,) of pixels (K, 3) by the nearest colorbar colour, and whether it is one (K,) bool."""
    rgb, value = lut
    dist = np.linalg.norm(rgb[None] - pixels[:, None], axis=2)
    k = dist.argmin(1)
    return value[k], dist[np.arange(len(k)), k] < MATCH


def read_panel(image: np.ndarray, left: int, lut: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """chi (24, 24) of one panel, rows N = 2..25, columns sqrt(M) = 2..25 (NaN: unreadable)."""
    ys = np.arange(BOTTOM - int(SIDE * CELL), BOTTOM)
    centres = BOTTOM - CELL * (np.arange(SIDE) + 0.5)  # pixel row of each cell centre (N = 2 at the bottom)
    floor = float(lut[1].min())
    chi = np.full((SIDE, SIDE), np.nan)
    for col in range(SIDE):
        x = int(round(left + CELL * (col + 0.5) - 0.5))
        value, ok = decode(image[ys, x].astype(float), lut)
        estimates: list[list[float]] = [[] for _ in range(SIDE)]
        for j in range(SIDE - 1):
            upper, lower = centres[j + 1], centres[j]
            inside = ok & (ys > upper + 1.5) & (ys < lower - 1.5)
            v, y = value[inside], ys[inside] + 0.5  # a pixel's value is at its centre
            if len(v) < 3:
                continue
            if np.all(v >= 0.995):
                at_upper = at_lower = 1.0
            elif np.all(v <= floor + 0.01):
                at_upper = at_lower = floor
            else:
                slope = (v < 0.995) & (v > floor + 0.01)  # off the colorbar's flat ends
                if slope.sum() < 2:
                    continue
                line = np.polyfit(y[slope], v[slope], 1)
                at_upper, at_lower = np.polyval(line, upper), np.polyval(line, lower)
            estimates[j + 1].append(min(float(at_upper), 1.0))
            estimates[j].append(min(float(at_lower), 1.0))
        for j in range(SIDE):
            if estimates[j]:
                chi[j, col] = float(np.clip(np.mean(estimates[j]), 0.0, 1.0))
    return chi


def contour_fit(chi: np.ndarray) -> tuple[float, float]:
    """Their herdability_plot.py's line: np.polyfit on the LEVEL contour's vertices, index coordinates.
    Cells under the legend (NaN, all in the gathered corner) count as 1."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    segments = np.vstack(ax.contour(np.nan_to_num(chi, nan=1.0), levels=[LEVEL]).allsegs[0])
    plt.close(fig)
    slope, intercept = np.polyfit(segments[:, 0], segments[:, 1], 1)
    return float(slope), float(intercept)


def smallest_n(chi: np.ndarray) -> dict[str, int | None]:
    """Per sqrt(M) (as a string key), the smallest N whose cell reaches LEVEL; None: none does."""
    out: dict[str, int | None] = {}
    for col in range(SIDE):
        passing = np.nonzero(chi[:, col] >= LEVEL)[0]
        out[str(col + 2)] = int(passing[0]) + 2 if len(passing) else None
    return out


def near_level(chi: np.ndarray, margin: float = 0.01) -> list[list[int]]:
    """[sqrt(M), N] of the cells read within ``margin`` of LEVEL (e.g. 0.98..1.0): whether such a
    cell reaches 0.99 is within the reading's error, so the smallest N there may be one lower."""
    rows, cols = np.nonzero(np.abs(np.nan_to_num(chi, nan=1.0) - LEVEL) < margin)
    return sorted([int(c) + 2, int(r) + 2] for r, c in zip(rows, cols) if chi[r, c] < 0.995)


def integer_fit(smallest: dict[str, int | None]) -> tuple[float, float]:
    """Least-squares N = a sqrt(M) + b over their integer smallest N, where it is above their grid's
    N = 2 (below it the grid cannot tell)."""
    points = [(int(r), n) for r, n in smallest.items() if n is not None and n > 2]
    x, y = np.array(points, dtype=float).T
    a, b = np.polyfit(x, y, 1)
    return float(a), float(b)


def comparison(ours: dict, theirs: dict, label: str) -> str:
    """Markdown: per sqrt(M) in 2..25 of our map, our smallest N, theirs, their chi at our N and N - 1."""
    lines = [
        f"# Our smallest N against the SINCRO {label.upper()}'s (digitized)",
        "",
        f"- ours: `{ours['command']}`",
        f"- theirs: {theirs['source']}",
        "",
        "| sqrt(M) | ours | theirs | their chi at our N | their chi at our N - 1 |",
        "|---|---|---|---|---|",
    ]
    chi = theirs[label]["chi"]
    gaps = []
    for key, n in sorted(ours["smallest_team"].items(), key=lambda kv: int(kv[0])):
        root = int(key)
        if not 2 <= root <= SIDE + 1 or n is None:
            continue
        their_n = theirs[label]["smallest_n"][key]
        at_n = chi[n - 2][root - 2] if n >= 2 else None
        below = chi[n - 3][root - 2] if n >= 3 else None
        if their_n is not None and their_n > 2:
            gaps.append(their_n - n)
        lines.append(
            f"| {root} | {n} | {'<= 2' if their_n == 2 else their_n} | {at_n if at_n is not None else ''} | "
            f"{below if below is not None else ''} |"
        )
    lines += [
        "",
        f"- where their grid tells (their N > 2): theirs - ours = {sorted(set(gaps))}, "
        f"one fewer at {sum(g > 0 for g in gaps)} of {len(gaps)} sqrt(M), more at {sum(g < 0 for g in gaps)}",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("png", help="stefanocovone/shepherding's comparison_plot.png")
    ap.add_argument("--out", required=True)
    ap.add_argument("--ours", help="a herdability map of ours (herdability_<controller>.json) to compare")
    ap.add_argument("--compare", help="Markdown file for the comparison with --ours (their PPO)")
    args = ap.parse_args()
    if bool(args.ours) != bool(args.compare):
        raise SystemExit("digitize: --ours and --compare go together")
    data = Path(args.png).read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    if digest != PNG_SHA256:
        raise SystemExit(f"digitize: {args.png} is not the figure this script's geometry is for (sha256 {digest})")
    from PIL import Image

    image = np.asarray(Image.open(args.png).convert("RGB")).astype(float)
    lut = colorbar(image)
    report: dict[str, object] = {
        "source": "stefanocovone/shepherding comparison_plot.png (commit 19508c6, sha256 " + PNG_SHA256 + ")",
        "command": "python experiments/sincro_reference/digitize.py PATH/comparison_plot.png --out " + args.out,
        "rows": "N = 2..25",
        "columns": "sqrt(M) = 2..25",
    }
    for name, left in PANELS.items():
        chi = read_panel(image, left, lut)
        a, b = contour_fit(chi)
        smallest = smallest_n(chi)
        ia, ib = integer_fit(smallest)
        report[name] = {
            "smallest_n": smallest,
            "smallest_n_fit": [round(ia, 3), round(ib, 3)],
            "near_level": near_level(chi),
            "fit_index": [round(a, 3), round(b, 3)],
            "fit": [round(a, 3), round(b + 2 - 2 * a, 3)],
            "chi": [[None if np.isnan(v) else round(float(v), 3) for v in row] for row in chi],
        }
        print(f"{name}: contour fit {a:.2f} x {b:+.2f} (index coordinates), N = {a:.2f} sqrt(M) {b + 2 - 2 * a:+.2f}")
        print(f"  smallest N per sqrt(M) 2..25: {list(smallest.values())}; their fit N = {ia:.2f} sqrt(M) {ib:+.2f}")
        print(f"  cells read within 0.01 of 0.99 (sqrt(M), N): {report[name]['near_level']}")
    Path(args.out).write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {args.out}")
    if args.ours:
        Path(args.compare).write_text(comparison(json.loads(Path(args.ours).read_text()), report, "ppo"))
        print(f"wrote {args.compare}")


if __name__ == "__main__":
    main()
