"""The multi-agent env's throughput (herding_v0, 10H-100T C=3, random actions) and the rule against the evaluator.

Env steps/s of one ParallelEnv (one step = the episode advances dt; the actions are drawn from the
action spaces before the timing, so the figure is env.step alone) and of the batched interface
(B episodes, one env step = one episode advancing one step, so B per batch step): medians over
``--repeats`` runs of ``--seconds`` s after a warm-up. Then the committed rule as a PettingZoo policy
(``env.rule_actions()`` every step) on seeds 0..S-1 against the evaluator's records of the same seeds
(``evaluate.run_chunk``): success and t_g per seed, and whether they are identical.

Usage (repository root, after source scripts/env.sh):
  nice -n 5 python bench/marl_throughput.py [--repeats 5] [--seconds 2] [--batch 256] [--seeds 20]
      [--out results/marl.json]
Writes the section "throughput" of OUT (its other sections kept; default runs/marl.json).
"""

from __future__ import annotations

import argparse
import shlex
import statistics
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np

from shepherd_core import registry
from shepherd_core.evaluation.evaluate import EvalConfig, run_chunk
from shepherd_core.evaluation.record_files import write_section
from shepherd_core.machine import machine_info
from shepherd_core.marl import herding_v0
from shepherd_core.params import load_params

SCENARIO = (10, 100, 3)
SECTION = "throughput"  # this tool's section of the record (python -m shepherd_core.marl.ippo writes "ippo")
POOL = 64  # distinct random action sets, cycled


def _rate(step: Callable[[int], None], per_step: int, seconds: float, repeats: int) -> list[float]:
    """Env steps/s of ``repeats`` timed runs of ``step(i)`` for ``seconds`` s each (after a warm-up)."""
    for i in range(20):
        step(i)
    rates = []
    for _ in range(repeats):
        n, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            for _ in range(10):
                step(n)
                n += 1
        rates.append(n * per_step / (time.perf_counter() - start))
    return rates


def single_env(seconds: float, repeats: int) -> list[float]:
    env = herding_v0.parallel_env(*SCENARIO)
    env.reset(seed=0)
    for agent in env.possible_agents:
        env.action_space(agent).seed(1)
    pool = [{a: env.action_space(a).sample() for a in env.possible_agents} for _ in range(POOL)]

    def step(i: int) -> None:
        if not env.agents:
            env.reset()
        env.step(pool[i % POOL])

    return _rate(step, 1, seconds, repeats)


def batched_env(batch_size: int, seconds: float, repeats: int) -> list[float]:
    batch = herding_v0.batch_env(*SCENARIO)
    batch.reset(list(range(batch_size)))
    high = batch.action_space.high.astype(float)
    pool = np.random.default_rng(1).uniform(-high, high, (POOL, batch_size, SCENARIO[0], 2))
    return _rate(lambda i: batch.step(pool[i % POOL]), batch_size, seconds, repeats)


def rule_against_evaluator(seeds: int) -> dict:
    """The rule in ParallelEnvs and the evaluator on seeds 0..S-1: per-seed success and t_g, identical or not."""
    params = load_params()
    cfg = EvalConfig(*SCENARIO, seeds, controllers=("policy",), workers=1, chunk=min(seeds, 32))
    controller = registry.make_controller("policy", params, cfg.model, "box")[0]
    start = time.perf_counter()
    records, _ = run_chunk(params, cfg, cfg.seeds, controller)
    eval_s = time.perf_counter() - start
    evaluator = {r["seed"]: (r["success"], r["gathering_time"]) for r in records}
    env, start = {}, time.perf_counter()
    for seed in cfg.seeds:
        par = herding_v0.parallel_env(*SCENARIO)
        par.reset(seed=seed)
        info = None
        while par.agents:
            info = next(iter(par.step(par.rule_actions())[4].values()))
        env[seed] = (info["t_g"] is not None, info["t_g"])
    env_s = time.perf_counter() - start
    rows = [
        {"seed": s, "env_success": env[s][0], "env_t_g": env[s][1], "eval_success": e[0], "eval_t_g": e[1]}
        for s, e in evaluator.items()
    ]
    return {
        "seeds": [0, seeds - 1],
        "identical": all(env[s] == evaluator[s] for s in evaluator),
        "success": sum(r["env_success"] for r in rows) / len(rows),
        "t_g_mean_s": statistics.mean(r["env_t_g"] for r in rows if r["env_success"]),
        "env_wall_s": round(env_s, 1),
        "evaluator_wall_s": round(eval_s, 1),
        "episodes": rows,
    }


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--out", type=Path, default=Path("runs/marl.json"))
    args = parser.parse_args(argv)
    if min(args.repeats, args.batch, args.seeds) < 1 or not args.seconds > 0:
        print("marl_throughput: error: --repeats, --batch, --seeds must be >= 1 and --seconds > 0", file=sys.stderr)
        return 2
    machine = machine_info()
    single = single_env(args.seconds, args.repeats)
    batched = batched_env(args.batch, args.seconds, args.repeats)
    rule = rule_against_evaluator(args.seeds)
    report = {
        "command": "python bench/marl_throughput.py " + shlex.join(argv),
        "machine": machine,
        "scenario": {"herders": SCENARIO[0], "targets": SCENARIO[1], "obstacles": SCENARIO[2]},
        "repeats": args.repeats,
        "seconds": args.seconds,
        "single": {"steps_per_s_median": statistics.median(single), "runs": single, "target": 3000},
        "batched": {
            "batch": args.batch,
            "steps_per_s_median": statistics.median(batched),
            "runs": batched,
            "target": 40000,
        },
        "rule_vs_evaluator": rule,
    }
    write_section(args.out, SECTION, report)
    print(
        f"single {report['single']['steps_per_s_median']:.0f} env steps/s, batched B={args.batch} "
        f"{report['batched']['steps_per_s_median']:.0f} env steps/s; rule = evaluator on {args.seeds} seeds: "
        f"{rule['identical']}; wrote {args.out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
