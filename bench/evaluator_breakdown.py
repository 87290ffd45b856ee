"""Where one evaluator episode-step of 10H-100T C=3 with the committed policy spends its time.

The evaluator's own chunk function runs (``evaluate.run_chunk``: BatchSim.sample, rollout.run_batch,
the records), one process, as its workers run it, on ``--chunk`` episodes (the
evaluator's default chunk) for ``--steps`` steps (nothing finishes that early, so every batch step
is ``--chunk`` episode-steps); timers are wrapped around the functions it calls
(bench/breakdown_timers.py). Pieces, exclusive wall time in microseconds per episode-step:

  selection + observation   selection.observe: one kernel (kernels.observe) selects each herder's target,
                            builds its observation and the idle commands; with_heading (a no-op here)
    of which selection      selection.select_targets (kernels.select_targets) timed alone on the run's state
  inference                 the policy (the inference kernel) on the rows with a target, read and
                            written in place (selection.drive)
  idle rule                 selection.apply_idle_rule (the default herding.yaml rule and its memory)
  selection glue            the rest of selection.herder_commands (masks, scatter of the commands)
  command conversion        rollout.herder_views + robot_commands (unicycle only; holonomic here)
  dynamics + metrics        dynamics.step_and_measure: one kernel (kernels.step_measure) steps the
                            physics and updates chi, t_g, path
    of which metrics        MetricsTracker.update (kernels.metrics_update) timed alone on the run's state
  dynamics: noise, copies   the rest of BatchSim.step (per-episode noise draws, state copies)
  hold                      HoldTracker.update (the hold after gathering)
  loop rest                 the chunk's wall minus the pieces (run_batch's loop, done masks, t)

Process overhead (``--workers 2``: the evaluator's own process and one worker, forked or spawned as
evaluate._start_method picks, take seeds from one queue): the worker start (fork, or spawn with its
imports; policy load, first-call kernel loads: the first
chunk of 1 step on a fresh worker minus the same chunk on the warm worker), pickling of the
worker's job, results and initializer arguments, batch setup (BatchSim.sample) and records counted
per ``--chunk`` episodes, each per occurrence and amortised over the episode-steps of the
end-to-end run. With ``--e2e`` the bench
runs ``scripts/evaluate ... --episodes 1000 --workers 2`` once and reports its wall.

Usage (repository root, after source scripts/env.sh):
  nice -n 10 python bench/evaluator_breakdown.py [--repeats 5] [--steps 300] [--e2e] [--out runs/evaluator_breakdown]
Writes OUT.md and OUT.json (medians over the repeats).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import pickle
import shlex
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
sys.path.insert(0, str(BENCH))

from breakdown_timers import Pieces, medians, write_outputs  # noqa: E402
from step_breakdown import timed  # noqa: E402  (median over repeats of one call, us)
from shepherd_core import dynamics, rollout, selection  # noqa: E402
from shepherd_core import registry  # noqa: E402
from shepherd_core.evaluation import evaluate  # noqa: E402
from shepherd_core.evaluation.evaluate import DEFAULT_MODEL, EvalConfig  # noqa: E402
from shepherd_core.hold import HoldTracker  # noqa: E402
from shepherd_core.machine import machine_info  # noqa: E402
from shepherd_core.metrics import MetricsTracker  # noqa: E402
from shepherd_core.params import load_params  # noqa: E402
from shepherd_core.sim import BatchSim  # noqa: E402

E2E = [
    "scripts/evaluate",
    "--herders", "10", "--targets", "100", "--obstacles", "3", "--episodes", "1000", "--seed", "0",
    "--controller", "policy", "--workers", "2", "--no-progress", "--out", "runs/e1000",
]  # fmt: skip
LOOP = [
    "selection + observation",
    "inference",
    "idle rule",
    "selection glue",
    "command conversion",
    "dynamics + metrics",
    "dynamics: noise, copies",
    "hold",
]


class TimedController:
    """The controller with its calls (``__call__`` and the in-place ``act_into`` that
    selection.drive uses) timed as ``inference``; every other attribute is the controller's."""

    def __init__(self, inner: Any, pieces: Pieces) -> None:
        self._inner = inner
        self._call = pieces.timed(inner, "inference")
        self._act_into = pieces.timed(inner.act_into, "inference")

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self._call(obs)

    def act_into(self, obs: np.ndarray, rows: np.ndarray, out: np.ndarray) -> None:
        self._act_into(obs, rows, out)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


def setup(chunk: int, steps: int) -> tuple[Any, EvalConfig, Any]:
    """Params, the evaluation config (10H-100T C=3, policy, ``chunk`` episodes of <= ``steps`` steps) and the
    controller, as evaluate.evaluate_controller builds them."""
    cfg = EvalConfig(
        herders=10,
        targets=100,
        obstacles=3,
        episodes=chunk,
        controllers=("policy",),
        model=str(DEFAULT_MODEL),
        max_steps=steps,
    )
    params = cfg.physics(load_params())
    controller, _ = registry.make_controller("policy", params, cfg.model, cfg.command_limit(params))
    evaluate.one_torch_thread()
    return params, cfg, controller


def instrument(pieces: Pieces) -> None:
    """Wrap the functions run_chunk calls with timers (module docstring)."""
    pieces.wrap(selection, "observe", "selection + observation")
    pieces.wrap(selection, "with_heading", "selection + observation")
    pieces.wrap(selection, "apply_idle_rule", "idle rule")
    pieces.wrap(rollout, "herder_commands", "selection glue")
    pieces.wrap(rollout, "herder_views", "command conversion")
    pieces.wrap(rollout, "robot_commands", "command conversion")
    pieces.wrap(dynamics, "step_and_measure", "dynamics + metrics")
    pieces.wrap(BatchSim, "step", "dynamics: noise, copies")
    pieces.wrap(HoldTracker, "update", "hold")
    pieces.wrap(evaluate, "sample_batch", "chunk setup")
    pieces.wrap(BatchSim, "summaries", "records")
    pieces.wrap(evaluate, "episode_record", "records")


def loop_repeats(params: Any, cfg: EvalConfig, controller: Any, repeats: int) -> list[dict[str, float]]:
    """Per repeat, one chunk through run_chunk under the timers: us per episode-step of each piece."""
    pieces = Pieces()
    timed_ctrl = TimedController(controller, pieces)
    instrument(pieces)
    rows = []
    try:
        evaluate.run_chunk(params, EvalConfig(**{**cfg.__dict__, "max_steps": 5}), cfg.seeds, timed_ctrl)  # warm-up
        for _ in range(repeats):
            pieces.reset()
            t0 = time.perf_counter()
            records, _ = evaluate.run_chunk(params, cfg, cfg.seeds, timed_ctrl, lambda n, chi: None)
            wall = time.perf_counter() - t0
            n = sum(r["steps"] for r in records)
            setup_s = pieces.wall.get("chunk setup", 0.0) + pieces.wall.get("records", 0.0)
            row = {k: v / n * 1e6 for k, v in pieces.wall.items() if k in LOOP}
            row["loop rest"] = (wall - setup_s) / n * 1e6 - sum(row.values())
            row["loop total"] = (wall - setup_s) / n * 1e6
            row["chunk setup s"] = pieces.wall.get("chunk setup", 0.0)
            row["records s"] = pieces.wall.get("records", 0.0)
            row["episode steps"] = float(n)
            rows.append(row)
    finally:
        pieces.unwrap()
    for row in rows:  # the same chunk without timers (alternating would need rewrapping: run after)
        t0 = time.perf_counter()
        evaluate.run_chunk(params, cfg, cfg.seeds, controller, lambda n, chi: None)
        row["uninstrumented chunk us"] = (time.perf_counter() - t0) / row["episode steps"] * 1e6
    return rows


def alone(params: Any, cfg: EvalConfig, repeats: int) -> dict[str, float]:
    """select_targets and MetricsTracker.update timed alone on a chunk's state after 100 steps, us per episode-step."""
    sim = BatchSim.sample(params, cfg.herders, cfg.targets, cfg.obstacles, cfg.seeds, 10**9)
    rng = np.random.default_rng(0)
    for _ in range(100):
        sim.step(rng.uniform(-1, 1, sim.herders.shape))
    b = sim.size
    metrics = MetricsTracker(b, cfg.herders, params)
    metrics.start(sim.targets)
    moved = sim.herders + 0.01
    return {
        "selection (alone)": timed(lambda: selection.select_targets(sim.herders, sim.targets, params), repeats) / b,
        "metrics (alone)": timed(lambda: metrics.update(sim.herders, moved, sim.targets), repeats) / b,
    }


def _first_chunk(cfg: EvalConfig) -> Any:
    """One 1-step chunk of seed 0 in this worker (evaluate._worker_chunk)."""
    return evaluate._worker_chunk(EvalConfig(**{**cfg.__dict__, "max_steps": 1}), [0])


def worker_start(params: Any, cfg: EvalConfig, repeats: int) -> list[dict[str, float]]:
    """Per repeat, seconds to a fresh worker's first 1-step chunk, and the same chunk on the warm worker; the
    worker starts as evaluate._run_parallel starts its own (evaluate._start_method)."""
    ctx = mp.get_context(evaluate._start_method())
    rows = []
    for _ in range(repeats):
        q = ctx.Queue()
        t0 = time.perf_counter()
        with ProcessPoolExecutor(
            1, mp_context=ctx, initializer=evaluate._worker_init, initargs=(params, "policy", cfg.model, q, "box")
        ) as pool:
            pool.submit(_first_chunk, cfg).result()
            first = time.perf_counter() - t0
            t1 = time.perf_counter()
            pool.submit(_first_chunk, cfg).result()
            warm = time.perf_counter() - t1
        rows.append({"first chunk s": first, "warm chunk s": warm, "worker start s": first - warm})
    return rows


def pickling(params: Any, cfg: EvalConfig, controller: Any, repeats: int) -> dict[str, float]:
    """us per dumps + loads of what crosses a process boundary: initargs (per worker), a chunk's (cfg, seeds) and
    its results (32 records of a 300-step chunk), and their sizes in bytes."""
    initargs = (params, "policy", cfg.model, None, "box")
    job = (cfg, cfg.seeds)
    results = evaluate.run_chunk(params, cfg, cfg.seeds, controller)

    def rt(obj: Any) -> float:
        return timed(lambda: pickle.loads(pickle.dumps(obj)), repeats)

    return {
        "initargs us": rt(initargs),
        "initargs bytes": float(len(pickle.dumps(initargs))),
        "chunk job us": rt(job),
        "chunk job bytes": float(len(pickle.dumps(job))),
        "chunk results us": rt(results),
        "chunk results bytes": float(len(pickle.dumps(results))),
    }


def end_to_end() -> dict[str, Any]:
    """Run scripts/evaluate once (E2E); its wall (process start to exit), its own wall_s and its episode-steps."""
    t0 = time.perf_counter()
    subprocess.run(E2E, cwd=ROOT, check=True)
    wall = time.perf_counter() - t0
    out = ROOT / "runs/e1000"
    path = out if out.is_file() else next(p for p in sorted(out.glob("*.json")) if "controllers" in p.read_text())
    report = json.loads(path.read_text())
    ctrl = report["controllers"]["policy"]
    steps = sum(e["steps"] for e in ctrl["episodes"])
    return {
        "command": shlex.join(E2E),
        "wall_s": wall,
        "evaluator_wall_s": ctrl["wall_s"],
        "episodes": len(ctrl["episodes"]),
        "episode_steps": steps,
        "results_file": str(path.relative_to(ROOT)),
    }


def overhead(
    loop: dict[str, float],
    start: dict[str, float],
    pick: dict[str, float],
    e2e: dict | None,
    chunk: int,
    workers: int = 2,
) -> dict[str, Any]:
    """Process-overhead rows (s per occurrence, occurrences, us per episode-step of the e2e run) and the e2e
    comparison: e2e wall x workers per episode-step against the loop's in-process cost."""
    episodes = e2e["episodes"] if e2e else 1000
    steps = e2e["episode_steps"] if e2e else float("nan")
    chunks = -(-episodes // chunk)
    spawned = workers - 1  # evaluate runs a share itself and starts the others, one job each
    rows = {
        "worker start": (start["worker start s"], spawned),
        "pickling: initargs": (pick["initargs us"] * 1e-6, spawned),
        "pickling: chunk job": (pick["chunk job us"] * 1e-6, spawned),
        "pickling: chunk results": (pick["chunk results us"] * 1e-6, spawned),
        "chunk setup (BatchSim.sample)": (loop["chunk setup s"], chunks),
        "records (summaries)": (loop["records s"], chunks),
    }
    table = {k: {"s_each": s, "count": c, "us_per_episode_step": s * c / steps * 1e6} for k, (s, c) in rows.items()}
    out: dict[str, Any] = {"rows": table, "chunks": chunks}
    if e2e:
        per = e2e["wall_s"] / steps * 1e6
        out.update(
            e2e_wall_us_per_episode_step=per,
            e2e_core_us_per_episode_step=per * workers,
            evaluator_core_us_per_episode_step=e2e["evaluator_wall_s"] / steps * 1e6 * workers,
            residual_core_us_per_episode_step=per * workers
            - loop["loop total"]
            - sum(r["us_per_episode_step"] for r in table.values()),
        )
    return out


def markdown(res: dict[str, Any], machine: dict[str, Any], command: str) -> list[str]:
    """The OUT.md lines: the loop table, the process table and the end-to-end comparison."""
    loop, al, ov, e2e = res["loop"], res["alone"], res["overhead"], res["e2e"]
    total = loop["loop total"]
    lines = [
        "# One evaluator episode-step of 10H-100T C=3 with the committed policy, by piece",
        "",
        f"- command: `{command}`",
        f"- machine: {machine['cpu']}, {machine['cpu_count']} cores ({machine['usable_cores']} usable), load at "
        f"start {machine['load_avg_at_start'][0]:.2f}, nice {machine['nice']}; torch {machine['torch']}, "
        f"numba {machine['numba']}",
        f"- loop: evaluate.run_chunk of {res['chunk']} episodes x {res['steps']} steps, one process; medians over "
        f"{res['repeats']} repeats (after a warm-up chunk)",
        "",
        "| piece | us per episode-step | share of loop |",
        "|---|---:|---:|",
    ]
    for k in [*LOOP, "loop rest"]:
        lines.append(f"| {k} | {loop.get(k, 0.0):.2f} | {100 * loop.get(k, 0.0) / total:.1f}% |")
        if k == "selection + observation":
            lines.append(f"| &nbsp;&nbsp;of which selection (select_targets alone) | {al['selection (alone)']:.2f} | |")
        if k == "dynamics + metrics":
            lines.append(f"| &nbsp;&nbsp;of which metrics (metrics_update alone) | {al['metrics (alone)']:.2f} | |")
    lines += [
        f"| **loop (wall)** | **{total:.2f}** | 100% |",
        f"| the same chunk without timers (incl. chunk setup and records) | {loop['uninstrumented chunk us']:.2f} | |",
        "",
        f"Process overhead of `--workers 2` (this process and 1 worker, started by {res['start_method']}; "
        "batch setup and records "
        f"counted per {res['chunk']} episodes, {ov['chunks']} times; amortised over the "
        "episode-steps of the end-to-end run):",
        "",
        "| piece | s each | count | us per episode-step |",
        "|---|---:|---:|---:|",
        *[
            f"| {k} | {r['s_each']:.4g} | {r['count']} | {r['us_per_episode_step']:.3g} |"
            for k, r in ov["rows"].items()
        ],
        "",
        f"- sizes: initargs {res['pickling']['initargs bytes']:.0f} B, chunk job "
        f"{res['pickling']['chunk job bytes']:.0f} B, chunk results {res['pickling']['chunk results bytes']:.0f} B; "
        f"worker start: first 1-step chunk on a fresh worker {res['worker']['first chunk s']:.2f} s, on the warm "
        f"worker {res['worker']['warm chunk s'] * 1e3:.1f} ms",
    ]
    lines += [
        "- the 'of which' rows time a separate kernel alone on the same state: the fused kernels do that work "
        "together, so the split is an estimate of the part, not a piece of the sum",
        "- the loop is timed on full chunks (no episode finishes in the timed steps); in the real run a chunk's "
        "last episodes run in a smaller batch, at a higher cost per episode-step: that is in the residual below",
    ]
    if e2e:
        lines += [
            "",
            f"End to end: `{e2e['command']}` (run once): {e2e['wall_s']:.1f} s wall (process start to exit; the "
            f"evaluator's own wall_s {e2e['evaluator_wall_s']:.1f} s), {e2e['episodes']} episodes, "
            f"{e2e['episode_steps']} episode-steps:",
            "",
            "| figure | us per episode-step |",
            "|---|---:|",
            f"| e2e wall | {ov['e2e_wall_us_per_episode_step']:.2f} |",
            f"| e2e wall x 2 workers (core-us) | {ov['e2e_core_us_per_episode_step']:.2f} |",
            f"| evaluator wall_s x 2 workers (core-us, no interpreter start) | "
            f"{ov['evaluator_core_us_per_episode_step']:.2f} |",
            f"| of which the parent's start and report (e2e wall - wall_s), core-us | "
            f"{(e2e['wall_s'] - e2e['evaluator_wall_s']) / e2e['episode_steps'] * 1e6 * 2:.2f} |",
            f"| in-process loop (table above) | {total:.2f} |",
            f"| residual: core-us - loop - process overhead (imbalance at the end, the other job on the cores, "
            f"the parent's start) | {ov['residual_core_us_per_episode_step']:.2f} |",
        ]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300, help="steps per timed chunk")
    parser.add_argument("--chunk", type=int, default=EvalConfig.chunk, help="episodes per chunk")
    parser.add_argument("--start-repeats", type=int, default=3, help="fresh worker starts timed")
    parser.add_argument("--e2e", action="store_true", help="also run scripts/evaluate (1000 episodes) once")
    parser.add_argument("--out", type=Path, default=Path("runs/evaluator_breakdown"), help="writes OUT.md, OUT.json")
    args = parser.parse_args(argv)
    command = "nice -n 10 python bench/evaluator_breakdown.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    machine = machine_info()
    params, cfg, controller = setup(args.chunk, args.steps)
    loops = loop_repeats(params, cfg, controller, args.repeats)
    loop = medians(loops)
    al = alone(params, cfg, args.repeats)
    pick = pickling(params, cfg, controller, args.repeats)
    starts = worker_start(params, cfg, args.start_repeats)
    start = medians(starts)
    e2e = end_to_end() if args.e2e else None
    res = {
        "chunk": args.chunk,
        "steps": args.steps,
        "repeats": args.repeats,
        "loop": loop,
        "alone": al,
        "pickling": pick,
        "worker": start,
        "start_method": evaluate._start_method(),
        "overhead": overhead(loop, start, pick, e2e, args.chunk),
        "e2e": e2e,
    }
    record = {
        "command": command.strip(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": machine,
        "result": res,
        "loop_repeats": loops,
        "worker_repeats": starts,
    }
    write_outputs(args.out, markdown(res, machine, command.strip()), record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
