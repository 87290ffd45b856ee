"""Herdability map in open fields (C = 0): the smallest team N that gathers M targets, per sqrt(M).

``python -m shepherd_core.studies.herdability --controller policy --roots 2,3,5 --out DIR``
probes, for each sqrt(M) in ``--roots`` and one controller, team sizes N until it finds the
smallest N whose ``--episodes`` E episodes (seeds S..S+E-1) gather, by ``--criterion``:

* ``all`` (default): every episode reaches chi* = 1 within ``--max-steps``.
* ``sincro``: the SINCRO group's test. Their herdability.py records each episode's peak chi,
  max_t chi(t), and averages it over the episodes; their herdability_plot.py draws the boundary
  at the 0.99 contour of that mean. A cell gathers when the mean peak chi over its E episodes is
  >= 0.99 (a cell may hold episodes that never reach chi = 1).

It is designed to be cheap:

* **monotone in N and M.** A team that gathers M targets is assumed to gather them with one more
  herder, and the smallest N for M is assumed not to fall as M grows; so each sqrt(M) starts at
  the previous answer scaled by the ratio of the sqrt(M) values (the boundary is near-linear in
  sqrt(M)), never below the previous answer, and steps N down (while it gathers) or up (until it
  gathers: one step up, then the cap ``--herders-max``, then bisection). A cell (N, M) is one
  *probe*; most sqrt(M) need two: the answer and the N below it.
* **early stop.** An episode ends once chi = 1 (the evaluator's rule); a probe runs its episodes
  in batches of ``--batch`` and stops at the first batch after which the cell can no longer
  gather (``all``: an episode that did not gather; ``sincro``: the peaks' shortfall
  sum(1 - peak) already exceeds 0.01 E), so a failing cell costs about one batch, not E episodes.
* **capped episodes.** ``--max-steps`` (default: the params file's episode_steps_multi) bounds
  each episode; the map is "gathers within max_steps x dt seconds".
* **resumable.** Every finished probe is appended to ``DIR/herdability_<controller>.json``; a rerun
  with the same setup skips the probes it holds (a different setup is refused).

``--idle-behavior`` picks the herders' idle rule (default: the herding file's; the packaged
herding.yaml's is ``search``); ``contain`` holds the gathered targets in, which the SINCRO
setting's strong noise (D = 1) needs. ``--herding`` takes another herding file
(config/sincro_herding.yaml: press, with contain's fence tuned to D = 1).
``--params`` takes a physics file (default the packaged shepherd.yaml): config/sincro_open_field.yaml
is the SINCRO group's setting as far as shepherd.yaml can express it (docs/results.md, "Open fields").
``python -m shepherd_core.studies.herdability_plot DIR`` draws the heatmap and the table.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core import registry
from shepherd_core.params import HerdingConfig, Params, ParamsError, load_herding, load_params
from shepherd_core.controllers.policy import PolicyError
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import run_batch
from shepherd_core.sim import BatchSim

FORMAT = 1


@dataclass(frozen=True)
class MapSetup:
    """What a map depends on: a results file holds probes of one setup only."""

    controller: str
    params_file: str
    params: dict[str, Any]
    episodes: int
    seed: int
    max_steps: int
    batch: int
    herders_min: int
    herders_max: int
    model: str
    idle_behavior: str
    herding_file: str
    criterion: str = "all"


def probe(
    params: Params, herding: HerdingConfig, setup: MapSetup, controller: Any, herders: int, targets: int
) -> dict[str, Any]:
    """One cell: run E episodes of N herders, M targets, C = 0 with the idle rule of ``herding``, in
    batches, stopping at the first failure.

    Returns {herders, targets, gathered (bool, by ``setup.criterion``), episodes (run), successes,
    mean_final_chi, peak_chi (max_t chi of each episode run), mean_peak_chi, t_g_steps (of the
    successes), wall_s}."""
    start = time.perf_counter()
    records, peaks = [], []
    for first in range(setup.seed, setup.seed + setup.episodes, setup.batch):
        seeds = list(range(first, min(first + setup.batch, setup.seed + setup.episodes)))
        sim = BatchSim.sample(params, herders, targets, 0, seeds, setup.max_steps)
        peak = np.zeros(len(seeds))

        def track(s: BatchSim, peak: np.ndarray = peak) -> None:
            np.maximum(peak, s.chi, out=peak)

        records += run_batch(sim, controller, None, None, track, herding)
        peaks += peak.tolist()
        if not _may_gather(setup, records, peaks):
            break
    successes = [r for r in records if r.success]
    return {
        "herders": herders,
        "targets": targets,
        "gathered": _gathers(setup, records, peaks),
        "episodes": len(records),
        "successes": len(successes),
        "mean_final_chi": sum(r.final_chi for r in records) / len(records),
        "peak_chi": [round(x, 4) for x in peaks],
        "mean_peak_chi": sum(peaks) / len(peaks),
        "t_g_steps": [r.gathering_step for r in successes],
        "wall_s": round(time.perf_counter() - start, 2),
    }


SINCRO_LEVEL = 0.99
"""The ``sincro`` criterion's level: the contour of the mean peak chi their herdability_plot.py draws."""


def _gathers(setup: MapSetup, records: list, peaks: list[float]) -> bool:
    """Whether a cell whose E episodes all ran gathers, by ``setup.criterion``."""
    if len(records) < setup.episodes:
        return False
    if setup.criterion == "sincro":
        return sum(peaks) / len(peaks) >= SINCRO_LEVEL
    return all(r.success for r in records)


def _may_gather(setup: MapSetup, records: list, peaks: list[float]) -> bool:
    """Whether the cell can still gather after the episodes run so far (early stop otherwise)."""
    if setup.criterion == "sincro":
        return sum(1.0 - p for p in peaks) <= (1.0 - SINCRO_LEVEL) * setup.episodes + 1e-9
    return all(r.success for r in records)


def smallest_team(
    cells: dict[tuple[int, int], dict[str, Any]], run, root: int, start: int, low: int, high: int
) -> int | None:
    """The smallest N in [low, high] whose cell (N, root^2) gathers, stepping from ``start``;
    ``run(N)`` probes a cell not in ``cells`` (keyed (N, M)) and stores it. None: even ``high`` fails."""
    m = root * root

    def gathers(n: int) -> bool:
        if (n, m) not in cells:
            run(n)
        return cells[(n, m)]["gathered"]

    n = min(max(start, low), high)
    if gathers(n):
        while n > low and gathers(n - 1):
            n -= 1
        return n
    if n < high and gathers(n + 1):
        return n + 1
    # Far from the start: the cap first (one probe decides "none"), then bisect (fails, gathers].
    lo, hi = n + 1, high
    if lo >= hi or not gathers(hi):
        return None
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if gathers(mid) else (mid, hi)
    return hi


def load_results(path: Path, setup: MapSetup) -> list[dict[str, Any]]:
    """The probes already in ``path`` (none when it does not exist); refuses another setup's file."""
    if not path.exists():
        return []
    report = json.loads(path.read_text())
    # maps written before --criterion counted "all"; before arena_half_width existed, had no walls
    stored = {"criterion": "all", **report.get("setup", {})}
    if "params" in stored:
        stored["params"] = {**stored["params"], "arena_half_width": stored["params"].get("arena_half_width", 0.0)}
    if stored != json.loads(json.dumps(asdict(setup))):
        raise ValueError(f"{path} holds a map of another setup: use another --out or delete it")
    return report["probes"]


def write_results(
    path: Path, setup: MapSetup, probes: list[dict[str, Any]], answers: dict[int, int | None], argv: list[str]
) -> None:
    """Write the map (setup, smallest team per sqrt(M), every probe) atomically."""
    report = {
        "format": FORMAT,
        "command": "python -m shepherd_core.studies.herdability " + " ".join(argv),
        "setup": asdict(setup),
        "smallest_team": {str(k): v for k, v in sorted(answers.items())},
        "probes": probes,
    }
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(report, indent=1) + "\n")
    tmp.replace(path)


def _roots(text: str) -> list[int]:
    roots = sorted({int(x) for x in text.split(",") if x.strip()})
    if not roots or roots[0] < 1:
        raise ValueError(f"--roots must be integers >= 1, got {text!r}")
    return roots


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--controller", choices=registry.controller_names(), required=True)
    ap.add_argument("--roots", default="2,3,4,5,7,10,13,16,20,25", help="sqrt(M) values, comma-separated")
    ap.add_argument("--episodes", type=int, default=20, help="episodes per cell (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--max-steps", type=int, default=None, help="episode cap (default: episode_steps_multi)")
    ap.add_argument("--batch", type=int, default=4, help="episodes per batch; a cell stops at the first failing batch")
    ap.add_argument("--herders-min", type=int, default=1)
    ap.add_argument("--herders-max", type=int, default=25)
    ap.add_argument("--params", default=None, help="physics file (default: the packaged shepherd.yaml)")
    ap.add_argument("--model", default=str(default_model_path()), help="policy file (default models/driving_policy.pt)")
    ap.add_argument(
        "--idle-behavior",
        choices=registry.idle_rule_names(),
        default=None,
        help="idle rule (default: the herding file's)",
    )
    ap.add_argument("--herding", default=None, help="herding file (default: the packaged herding.yaml)")
    ap.add_argument(
        "--criterion",
        choices=("all", "sincro"),
        default="all",
        help="when a cell gathers: all (every episode reaches chi = 1) or sincro (mean peak chi >= 0.99)",
    )
    ap.add_argument("--out", required=True, help="directory of herdability_<controller>.json")
    args = ap.parse_args(argv)
    try:
        roots = _roots(args.roots)
        params = load_params(args.params)
        herding = load_herding(args.herding)
        if args.idle_behavior is not None:
            herding = herding.replace(idle_behavior=args.idle_behavior)
        for name in ("episodes", "batch", "herders_min"):
            if getattr(args, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
        if args.herders_max < args.herders_min:
            raise ValueError(f"--herders-max must be >= --herders-min ({args.herders_min}), got {args.herders_max}")
        if args.max_steps is not None and args.max_steps < 1:
            raise ValueError(f"--max-steps must be >= 1, got {args.max_steps}")
    except (ValueError, ParamsError, OSError) as exc:
        print(f"herdability: {exc}", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(1)
    try:
        controller, _ = registry.make_controller(args.controller, params, args.model)
    except PolicyError as exc:
        print(f"herdability: {exc}", file=sys.stderr)
        return 2
    setup = MapSetup(
        args.controller,
        args.params or "shepherd.yaml (packaged)",
        {k: v for k, v in asdict(params).items()},
        args.episodes,
        args.seed,
        args.max_steps or params.episode_steps_multi,
        args.batch,
        args.herders_min,
        args.herders_max,
        Path(args.model).name,
        herding.idle_behavior,
        args.herding or "herding.yaml (packaged)",
        args.criterion,
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"herdability_{args.controller}.json"
    try:
        probes = load_results(path, setup)
    except ValueError as exc:
        print(f"herdability: {exc}", file=sys.stderr)
        return 2
    cells = {(p["herders"], p["targets"]): p for p in probes}
    answers: dict[int, int | None] = {}
    previous: tuple[int, int] | None = None  # (sqrt(M), smallest N) of the last sqrt(M)
    for root in roots:
        start = args.herders_min if previous is None else max(previous[1], round(previous[1] * root / previous[0]))

        def run(n: int, root: int = root) -> None:
            cell = probe(params, herding, setup, controller, n, root * root)
            cells[(n, root * root)] = cell
            probes.append(cell)
            write_results(path, setup, probes, answers, argv)
            verdict = "gathers" if cell["gathered"] else "fails"
            print(
                f"sqrt(M)={root} N={n}: {verdict} ({cell['successes']}/{cell['episodes']}, "
                f"mean chi {cell['mean_final_chi']:.3f}, mean peak chi {cell['mean_peak_chi']:.3f}, "
                f"{cell['wall_s']:.0f} s)",
                flush=True,
            )

        answer = smallest_team(cells, run, root, start, args.herders_min, args.herders_max)
        answers[root] = answer
        write_results(path, setup, probes, answers, argv)
        print(f"sqrt(M)={root}: smallest N = {answer if answer is not None else f'> {args.herders_max}'}", flush=True)
        if answer is None:
            break  # monotone: every larger M fails too
        previous = (root, answer)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
