"""Collision guard measurement: success, t_g and contacts with bodies, against the point bodies.

``python experiments/collision_guard/measure.py --herders 5 --targets 10 --obstacles 1 --radius 0.3
--episodes 50 [--guard barrier] [--set guard_margin=0.2 ...] --out runs/collision_guard/NAME.json``

Runs the policy controller through :func:`shepherd_core.rollout.run_batch` (the evaluator's loop)
on seeds S..S+E-1 twice: with r_H = r_T = ``radius`` and the guard, and with the paper's points
(radius 0, no guard), and records per episode success, t_g and, for the bodies run, the minimum
over the episode of the centre distance minus the two radii per pair kind (herder-herder,
herder-target, target-target) after the first step (the sampled start ignores radii: its gaps are
recorded apart) and the fraction of steps with any herder-herder / herder-target /
target-target contact (centre distance < r_i + r_j). Writes a JSON file and prints a summary.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from shepherd_core import registry
from shepherd_core.params import load_herding, load_params
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import StepHook, run_batch
from shepherd_core.sim import BatchSim


class Contacts(StepHook):
    """Per episode: min gap (centre distance - radii) per pair kind and contact step counts."""

    def __init__(self, rh: float, rt: float) -> None:
        self.rh, self.rt = rh, rt

    def start(self, sim: BatchSim) -> None:
        b = sim.herders.shape[0]
        self.gap = np.full((b, 3), np.inf)
        self.steps = np.zeros((b, 3), dtype=np.int64)
        self.live = np.zeros(b, dtype=np.int64)
        self.initial = self._gaps(sim)  # the sampled start (radii ignored by the sampler): not the guard's

    def _gaps(self, sim: BatchSim) -> np.ndarray:
        h, t = sim.herders, sim.targets
        n, m = h.shape[1], t.shape[1]
        hh = np.linalg.norm(h[:, :, None] - h[:, None], axis=-1) + np.where(np.eye(n, dtype=bool), np.inf, 0)
        ht = np.linalg.norm(h[:, :, None] - t[:, None], axis=-1)
        tt = np.linalg.norm(t[:, :, None] - t[:, None], axis=-1) + np.where(np.eye(m, dtype=bool), np.inf, 0)
        gaps = np.stack(
            (
                hh.min(axis=(1, 2)) - 2 * self.rh,
                ht.min(axis=(1, 2)) - self.rh - self.rt,
                tt.min(axis=(1, 2)) - 2 * self.rt,
            ),
            axis=1,
        )
        return gaps

    def step(self, sim: BatchSim) -> None:
        gaps = self._gaps(sim)
        live = ~sim.done
        self.gap[live] = np.minimum(self.gap[live], gaps[live])
        self.steps[live] += gaps[live] < 0
        self.live[live] += 1


def run(args: argparse.Namespace, seeds: list[int], bodies: bool) -> list[dict]:
    import torch

    torch.set_num_threads(1)
    r = args.radius if bodies else 0.0
    params = load_params(herder_radius=r, target_radius=r)
    herding = load_herding(**(dict(args.settings) | {"collision_guard": args.guard if bodies else "none"}))
    controller, _ = registry.make_controller("policy", params, default_model_path())
    sim = BatchSim.sample(params, args.herders, args.targets, args.obstacles, seeds, args.max_steps)
    hook = Contacts(r, r)
    summaries = run_batch(sim, controller, None, args.sensing_radius, hook, herding)
    out = []
    for k, s in enumerate(summaries):
        rec = {"seed": seeds[k], "success": bool(s.success), "t_g_steps": int(s.gathering_step) if s.success else None}
        if bodies:
            live = max(int(hook.live[k]), 1)
            rec.update(
                min_gap_hh=float(hook.gap[k, 0]),
                min_gap_ht=float(hook.gap[k, 1]),
                min_gap_tt=float(hook.gap[k, 2]),
                contact_frac_hh=float(hook.steps[k, 0] / live),
                contact_frac_ht=float(hook.steps[k, 1] / live),
                contact_frac_tt=float(hook.steps[k, 2] / live),
                initial_gap_hh=float(hook.initial[k, 0]),
                initial_gap_ht=float(hook.initial[k, 1]),
                initial_gap_tt=float(hook.initial[k, 2]),
            )
        out.append(rec)
    return out


def _job(a):
    return run(*a)


def summarize(bodies: list[dict], points: list[dict]) -> dict:
    both = [(b, p) for b, p in zip(bodies, points) if b["success"] and p["success"]]
    ratio = np.mean([b["t_g_steps"] for b, _ in both]) / np.mean([p["t_g_steps"] for _, p in both]) if both else None
    tg = [b["t_g_steps"] for b in bodies if b["success"]]
    tp = [p["t_g_steps"] for p in points if p["success"]]
    s = {
        "episodes": len(bodies),
        "success_bodies": float(np.mean([b["success"] for b in bodies])),
        "success_points": float(np.mean([p["success"] for p in points])),
        "t_g_bodies_mean_steps": float(np.mean(tg)) if tg else None,
        "t_g_points_mean_steps": float(np.mean(tp)) if tp else None,
        "t_g_ratio_paired": float(ratio) if ratio is not None else None,
    }
    for kind in ("hh", "ht", "tt"):
        s[f"min_gap_{kind}"] = float(min(b[f"min_gap_{kind}"] for b in bodies))
        s[f"episodes_with_contact_{kind}"] = int(sum(b[f"contact_frac_{kind}"] > 0 for b in bodies))
        s[f"contact_frac_{kind}_mean"] = float(np.mean([b[f"contact_frac_{kind}"] for b in bodies]))
        s[f"episodes_starting_in_contact_{kind}"] = int(sum(b[f"initial_gap_{kind}"] < 0 for b in bodies))
    return s


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--herders", type=int, default=5)
    ap.add_argument("--targets", type=int, default=10)
    ap.add_argument("--obstacles", type=int, default=1)
    ap.add_argument("--radius", type=float, default=0.3)
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--guard", default="barrier")
    ap.add_argument("--sensing-radius", type=float, default=None)
    ap.add_argument("--max-steps", type=int, default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=25)
    ap.add_argument("--points", type=Path, default=None, help="reuse the points run of this JSON file")
    ap.add_argument("--set", dest="settings", action="append", default=[], type=lambda kv: kv.split("="))
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    args.settings = [(k, float(v)) for k, v in args.settings]
    seeds = list(range(args.seed, args.seed + args.episodes))
    chunks = [seeds[i : i + args.chunk] for i in range(0, len(seeds), args.chunk)]
    start = time.perf_counter()
    reuse = json.loads(args.points.read_text())["points"] if args.points else None
    jobs = [(args, c, True) for c in chunks] + ([] if reuse else [(args, c, False) for c in chunks])
    with ProcessPoolExecutor(args.workers) as pool:
        res = list(pool.map(_job, jobs))
    bodies = [r for part in res[: len(chunks)] for r in part]
    points = reuse if reuse else [r for part in res[len(chunks) :] for r in part]
    points = [p for p in points if p["seed"] in set(seeds)]
    summary = summarize(bodies, points)
    summary["wall_s"] = time.perf_counter() - start
    args.out.parent.mkdir(parents=True, exist_ok=True)
    setup = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    args.out.write_text(json.dumps({"setup": setup, "summary": summary, "bodies": bodies, "points": points}, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
