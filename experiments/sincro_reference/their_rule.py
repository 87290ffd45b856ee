"""Does config/sincro_open_field.yaml reproduce the SINCRO group's setting? A check with their own herder.

Two implementations of their heuristic herder (stefanocovone/shepherding, control_rules.py:
select_targets + herder_actions: each herder takes the target farthest from the goal among those it
is the closest herder to, inside the goal or not, and moves with u = {5 (T + (lambda/2) T/|T| - H)}_8
per axis; a herder with none heads for the goal at v_H), on the same cells and seeds:

* ``theirs``: their Shepherding-v0 step (shepherding/envs/shepherding.py) transcribed in numpy:
  D = 1, dt = 0.05, k_T = 3, lambda = 2.5, rho_g = 5, walls at +-25, initial radius uniform in
  [6, 22.5]; one numpy stream per seed.
* ``ours``: our core (shepherd_core.sim.BatchSim, the kernels) with config/sincro_open_field.yaml and
  their heuristic as the driving controller; a herder with no admissible target (none outside the
  goal in its cell) runs the press idle rule of config/sincro_herding.yaml, which is their herder
  on the targets inside the goal.

Each prints, per cell (N, M), the peak chi of each episode (max_t chi, their herdability.py's
measure) and the step it reached chi = 1 (-1: never), capped at --max-steps (their 100000).
``python experiments/sincro_reference/their_rule.py --cells 8x100,9x100 --seeds 0..3``
(``--which theirs --density area``: their step from our initial density.)
"""

from __future__ import annotations

import argparse

import numpy as np

ALPHA, V_MAX, LAM, RHO, K_T, D, DT, HALF = 5.0, 8.0, 2.5, 5.0, 3.0, 1.0, 0.05, 25.0


def their_actions(h: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Their select_targets + herder_actions for one episode: h (N, 2), t (M, 2) -> u (N, 2)."""
    d = np.linalg.norm(t[None] - h[:, None], axis=2)
    mask = np.zeros_like(d, dtype=bool)
    mask[np.argmin(d, axis=0), np.arange(t.shape[0])] = True
    value = np.where(mask, np.linalg.norm(t, axis=1)[None], -np.inf)
    chosen, none = np.argmax(value, axis=1), ~mask.any(1)
    u = np.zeros_like(h)
    r_h = np.linalg.norm(h, axis=1)
    home = none & ~(r_h < RHO)
    u[home] = -V_MAX * h[home] / r_h[home, None]
    tc = t[chosen]
    goal = tc + (LAM / 2) * tc / np.linalg.norm(tc, axis=1, keepdims=True)
    u[~none] = -ALPHA * (h[~none] - goal[~none])
    return np.clip(u, -V_MAX, V_MAX)


def theirs(n: int, m: int, seed: int, max_steps: int, density: str = "radius") -> tuple[float, int]:
    """Their env's step (Shepherding-v0) with their heuristic: (peak chi, step of chi = 1 or -1).
    density ``radius``: their starts (radius uniform in [rho_g + 1, 22.5]); ``area``: ours (uniform in
    the disc of radius 22.5, the goal included)."""
    rng = np.random.default_rng(seed)
    if density == "area":
        r = 0.9 * HALF * np.sqrt(rng.uniform(0.0, 1.0, n + m))
    else:
        r = rng.uniform(RHO + 1, 0.9 * HALF, n + m)
    a = rng.uniform(0, 2 * np.pi, n + m)
    p = np.column_stack((r * np.cos(a), r * np.sin(a)))
    h, t = p[:n].copy(), p[n:].copy()
    peak = 0.0
    for k in range(max_steps):
        u = their_actions(h, t)
        h_new = np.clip(h + u * DT, -HALF, HALF)
        diff = h[:, None] - t[None]
        dist = np.linalg.norm(diff, axis=2)
        unit = np.where((dist < LAM)[..., None], diff, 0) / np.maximum(dist[..., None], 1e-6)
        push = -K_T * np.sum((LAM - dist[..., None]) * unit, axis=0)
        t = np.clip(t + np.sqrt(2 * D * DT) * rng.normal(size=(m, 2)) + push * DT, -HALF, HALF)
        h = h_new
        chi = float(np.mean(np.linalg.norm(t, axis=1) < RHO))
        peak = max(peak, chi)
        if chi == 1.0:
            return peak, k + 1
    return peak, -1


def ours(n: int, m: int, seeds: list[int], max_steps: int) -> list[tuple[float, int]]:
    """Our core in config/sincro_open_field.yaml with their heuristic driving: (peak chi, step) per seed."""
    from shepherd_core.params import load_herding, load_params
    from shepherd_core.rollout import run_batch
    from shepherd_core.sim import BatchSim

    params = load_params("config/sincro_open_field.yaml")
    herding = load_herding("config/sincro_herding.yaml")

    def drive(obs: np.ndarray) -> np.ndarray:  # [H, T*, P] (K, 6) -> (K, 2): their herder_actions
        h, t = obs[:, 0:2], obs[:, 2:4]
        goal = t + (LAM / 2) * t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
        return np.clip(-ALPHA * (h - goal), -V_MAX, V_MAX)

    sim = BatchSim.sample(params, n, m, 0, seeds, max_steps)
    peak = np.zeros(len(seeds))
    records = run_batch(sim, drive, None, None, lambda s: np.maximum(peak, s.chi, out=peak), herding)
    return [(float(p), r.gathering_step) for p, r in zip(peak, records)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", default="8x100,9x100", help="NxM cells, comma-separated")
    ap.add_argument("--seeds", default="0..3", help="first..last")
    ap.add_argument("--max-steps", type=int, default=100000)
    ap.add_argument("--which", choices=("theirs", "ours", "both"), default="both")
    ap.add_argument(
        "--density",
        choices=("radius", "area"),
        default="radius",
        help="initial positions of their step: theirs (radius) or ours (area)",
    )
    args = ap.parse_args()
    first, last = (int(x) for x in args.seeds.split(".."))
    seeds = list(range(first, last + 1))
    for cell in args.cells.split(","):
        n, m = (int(x) for x in cell.split("x"))
        rows = {}
        if args.which in ("theirs", "both"):
            rows["theirs" if args.density == "radius" else "theirs, our density"] = [
                theirs(n, m, s, args.max_steps, args.density) for s in seeds
            ]
        if args.which in ("ours", "both"):
            rows["ours"] = ours(n, m, seeds, args.max_steps)
        for name, out in rows.items():
            peaks = [round(p, 3) for p, _ in out]
            print(
                f"N={n} M={m} {name}: mean peak chi {np.mean(peaks):.3f}, peaks {peaks}, "
                f"chi = 1 at steps {[k for _, k in out]} (seeds {args.seeds})",
                flush=True,
            )


if __name__ == "__main__":
    main()
