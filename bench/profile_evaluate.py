"""Profile the evaluator's hot loop on a small run and extrapolate the wall time of E episodes.

    nice -n 10 python bench/profile_evaluate.py [--episodes 32] [--steps 2000] [--controller policy]
        [--model models/driving_policy.pt] [--chunks 8,16,32] [--mean-steps 9490] [--out results/multi/profile.md]

Runs ``--episodes`` 10H-100T C=3 episodes for ``--steps`` steps (the limit; episodes that gather
earlier drop out) through ``evaluate.run_chunk`` under cProfile, reports the cost per batch step
and per episode step, the functions that dominate, and for each chunk size in ``--chunks`` an
unprofiled timing of ``--timing-steps`` steps. Extrapolation: E x mean episode length x cost per
episode step (``--mean-steps`` default: the paper's mean t_g, 9.49e3 steps).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import shlex
import sys
import time
from pathlib import Path

from shepherd_core import registry
from shepherd_core.evaluation.evaluate import DEFAULT_MODEL, EvalConfig, run_chunk
from shepherd_core.machine import machine_info
from shepherd_core.params import load_params


def timed_chunk(params, cfg: EvalConfig, controller, profile: bool) -> tuple[float, float, int, pstats.Stats | None]:
    """Wall seconds, CPU seconds of this process, episode steps done, and the profile of one chunk.

    CPU time is the figure to compare on a shared machine: wall time also counts the time
    the scheduler gives to other jobs.
    """
    prof = cProfile.Profile() if profile else None
    start, cpu = time.perf_counter(), time.process_time()
    if prof:
        prof.enable()
    records, _ = run_chunk(params, cfg, cfg.seeds, controller)
    if prof:
        prof.disable()
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    return wall, cpu, sum(r["steps"] for r in records), (pstats.Stats(prof) if prof else None)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=32)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--controller", choices=registry.controller_names(), default="policy")
    parser.add_argument("--model", default=str(DEFAULT_MODEL))
    parser.add_argument("--chunks", default="8,16,32,64", help="chunk sizes to time without the profiler")
    parser.add_argument("--timing-steps", type=int, default=300)
    parser.add_argument(
        "--mean-steps", type=float, default=9490.0, help="mean episode length used to extrapolate (steps)"
    )
    parser.add_argument("--target-episodes", type=int, default=1000)
    parser.add_argument("--out", type=Path, default=Path("results/multi/profile.md"))
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    params = load_params()
    controller, _ = registry.make_controller(args.controller, params, args.model)
    cfg = EvalConfig(
        herders=10,
        targets=100,
        obstacles=3,
        episodes=args.episodes,
        controllers=(args.controller,),
        model=args.model,
        max_steps=args.steps,
    )
    machine = machine_info()
    wall, cpu, ep_steps, stats = timed_chunk(params, cfg, controller, profile=True)
    per_ep = wall / ep_steps

    buf = io.StringIO()
    stats.stream = buf
    stats.sort_stats("tottime").print_stats(16)
    total = sum(v[2] for v in stats.stats.values())  # tottime summed = profiled time
    by_module: dict[str, float] = {}
    for (file, _, _), v in stats.stats.items():
        key = Path(file).name if "shepherd" in file else ("torch" if "torch" in file else "numpy/other")
        by_module[key] = by_module.get(key, 0.0) + v[2]

    timings = []
    for b in (int(v) for v in args.chunks.split(",") if v.strip()):
        c = EvalConfig(**{**cfg.__dict__, "episodes": b, "max_steps": args.timing_steps})
        w, u, n, _ = timed_chunk(params, c, controller, profile=False)
        timings.append((b, w / args.timing_steps * 1e3, w / n * 1e6, u / n * 1e6))

    best = min(timings, key=lambda t: t[3]) if timings else (args.episodes, 0.0, per_ep * 1e6, cpu / ep_steps * 1e6)
    extrap = args.target_episodes * args.mean_steps * best[3] * 1e-6
    lines = [
        "# Evaluator hot-loop profile (10H-100T, C=3)",
        "",
        f"- command: `nice -n 10 python bench/profile_evaluate.py {shlex.join(sys.argv[1:])}`",
        f"- machine: {machine['cpu']}, {machine['cpu_count']} cores, load at start "
        f"{machine['load_avg_at_start'][0]:.2f}, nice {os.nice(0)}; torch threads 1; "
        f"numpy {machine['numpy']}, torch {machine['torch']}",
        f"- controller {args.controller}; profiled run: {args.episodes} episodes x <= {args.steps} steps = "
        f"{ep_steps} episode steps in {wall:.1f} s (under cProfile)",
        f"- cost: {wall / args.steps * 1e3:.2f} ms per batch step, {per_ep * 1e6:.0f} us wall / "
        f"{cpu / ep_steps * 1e6:.0f} us CPU per episode step (profiled)",
        "",
        f"Unprofiled, {args.timing_steps} steps per chunk:",
        "",
        "| chunk B | wall ms per batch step | wall us per episode step | CPU us per episode step |",
        "|---:|---:|---:|---:|",
        *[f"| {b} | {ms:.2f} | {us:.0f} | {cu:.0f} |" for b, ms, us, cu in timings],
        "",
        f"Extrapolated time for E = {args.target_episodes} episodes of mean length {args.mean_steps:.0f} steps, one "
        f"process on a free core, chunk {best[0]} "
        f"(CPU time per episode step x episode steps): {extrap:.0f} s = {extrap / 60:.1f} min per controller. It "
        "ignores the slower tail of each chunk; "
        "`--workers W` divides it by up to W on W free cores; on a shared machine multiply by wall/CPU.",
        "",
        "Profiled time by source file (tottime):",
        "",
        "| file | s | share |",
        "|---|---:|---:|",
        *[f"| {k} | {v:.2f} | {100 * v / total:.0f}% |" for k, v in sorted(by_module.items(), key=lambda kv: -kv[1])],
        "",
        "```",
        *buf.getvalue().strip().splitlines()[-22:],
        "```",
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:14]))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
