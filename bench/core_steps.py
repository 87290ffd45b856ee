"""Core benchmark: the compiled kernels ("new") against the numpy oracle ("old"), in one run.

Rows (medians over ``--repeats``, ratios old/new; episodes never finish while timed):
  closed_loop_10h100t   closed loop 10H-100T C=3 with the committed policy, per episode step:
                        one process (chunk 32), and on 2 cores as worker processes (2 x chunk 32)
                        and as kernel threads (chunk 64, numba parallel variants, 2 threads);
  closed_loop_50h500t   closed loop 50H-500T C=5 with the policy, per episode step (chunk 8);
  world_step            the world node's step of one 10H-100T C=3 episode: BatchSim.step (B=1)
                        and the herders' target selection;
  driving_batch         the 1H-1T training env, DrivingBatch.step of 4096 envs (env steps/s);
  start                 first start of a process (import, load the policy, 1 closed-loop step of
                        10H-100T) on a cold kernel cache (empty NUMBA_CACHE_DIR) and a warm one.
Old = tests/numpy_oracle.py (the pre-kernel numpy core). Writes results/core_benchmark.json and .md.

Usage (repository root, after source scripts/env.sh):
  nice -n 10 python bench/core_steps.py [--repeats 5] [--seconds 0.5] [--out results/core_benchmark]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # torch and numba thread pools on few cores

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import numpy_oracle as O  # noqa: E402
from shepherd_core import dynamics, kernels, selection  # noqa: E402
from shepherd_core.controllers.policy import load_policy  # noqa: E402
from shepherd_core.driving_env import DrivingBatch  # noqa: E402
from shepherd_core.machine import machine_info  # noqa: E402
from shepherd_core.params import load_params, load_training  # noqa: E402
from shepherd_core.paths import default_model_path  # noqa: E402
from shepherd_core.sim import BatchSim  # noqa: E402

ENDLESS = 10**9  # episode limit while timing: nothing freezes


def median_per_call(fn, seconds: float, repeats: int) -> float:
    """Median over ``repeats`` of the wall time of one ``fn()`` call, each repeat ~``seconds`` long."""
    fn()  # warm-up (compilation, caches)
    t0 = time.perf_counter()
    fn()
    calls = max(1, int(seconds / max(time.perf_counter() - t0, 1e-9)))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls)
    return float(np.median(times))


def paired(old, new, seconds: float, repeats: int) -> tuple[float, float]:
    """Median wall time of one call of ``old`` and of ``new``, their repeats alternating (load
    changes on a shared machine hit both alike); each repeat ~``seconds`` long, after a warm-up."""
    calls = []
    for fn in (old, new):
        fn()
        t0 = time.perf_counter()
        fn()
        calls.append(max(1, int(seconds / max(time.perf_counter() - t0, 1e-9))))
    times: tuple[list, list] = ([], [])
    for _ in range(repeats):
        for k, fn in enumerate((old, new)):
            t0 = time.perf_counter()
            for _ in range(calls[k]):
                fn()
            times[k].append((time.perf_counter() - t0) / calls[k])
    return float(np.median(times[0])), float(np.median(times[1]))


def new_loop(params, controller, n: int, m: int, c: int, batch: int):
    sim = BatchSim.sample(params, n, m, c, list(range(batch)), max_steps=ENDLESS)

    def step() -> None:
        sim.step(
            selection.herder_commands(controller, sim.herders, sim.targets, sim.obstacles, params, episodes=~sim.done)
        )

    return step


def old_loop(params, controller, n: int, m: int, c: int, batch: int):
    sim = O.OracleSim(BatchSim.sample(params, n, m, c, list(range(batch)), max_steps=ENDLESS))
    return lambda: sim.step_closed_loop(controller)


def closed_loop_row(params, policy, n, m, c, batch, seconds, repeats) -> dict:
    old, new = paired(
        old_loop(params, policy, n, m, c, batch), new_loop(params, policy, n, m, c, batch), seconds, repeats
    )
    old, new = old / batch, new / batch
    return {"old_us": 1e6 * old, "new_us": 1e6 * new, "ratio": old / new, "batch": batch}


# --- 2 cores: worker processes ------------------------------------------------------------------

_W: dict = {}


def _worker_init(old: bool, batch: int) -> None:
    import torch

    torch.set_num_threads(1)
    params = load_params()
    make = old_loop if old else new_loop
    _W["step"] = make(params, load_policy(default_model_path()), 10, 100, 3, batch)
    _W["step"]()


def _worker_run(steps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(steps):
        _W["step"]()
    return time.perf_counter() - t0


def two_processes(old: bool, batch: int, seconds: float, repeats: int, per_step_guess: float) -> float:
    """us per episode step with 2 worker processes of ``batch`` episodes each, stepping together."""
    steps = max(5, int(seconds / (per_step_guess * batch)))
    ctx = mp.get_context("spawn")
    times = []
    with ctx.Pool(2, initializer=_worker_init, initargs=(old, batch)) as pool:
        pool.map(_worker_run, [2, 2], chunksize=1)
        for _ in range(repeats):
            t0 = time.perf_counter()
            pool.map(_worker_run, [steps, steps], chunksize=1)
            times.append((time.perf_counter() - t0) / (steps * 2 * batch))
    return 1e6 * float(np.median(times))


def threaded_kernels() -> dict:
    """Parallel variants (prange over episodes on numba threads) of the fused kernels; not cached."""
    from numba import njit

    return {
        name: njit(parallel=True, error_model="numpy")(getattr(kernels, name).py_func)
        for name in ("observe", "step_measure")
    }


def two_cores_row(params, policy, seconds, repeats, serial_us: float) -> dict:
    import numba
    import torch

    procs = two_processes(False, 32, seconds, repeats, serial_us * 1e-6)
    old_procs = two_processes(True, 32, seconds, max(1, repeats // 2), serial_us * 15e-6)
    serial64 = median_per_call(new_loop(params, policy, 10, 100, 3, 64), seconds, repeats) / 64
    saved = {k: getattr(kernels, k) for k in ("observe", "step_measure")}
    numba.set_num_threads(2)
    torch.set_num_threads(1)
    try:
        for k, fn in threaded_kernels().items():
            setattr(kernels, k, fn)
        threads = median_per_call(new_loop(params, policy, 10, 100, 3, 64), seconds, repeats) / 64
    finally:
        for k, fn in saved.items():
            setattr(kernels, k, fn)
    return {
        "processes_us": procs,
        "threads_us": 1e6 * threads,
        "serial_chunk64_us": 1e6 * serial64,
        "old_processes_us": old_procs,
        "ratio": old_procs / min(procs, 1e6 * threads),
        "faster": "processes" if procs <= 1e6 * threads else "threads",
    }


# --- world node and training env ------------------------------------------------------------------


def world_step_row(params, seconds, repeats) -> dict:
    rng = np.random.default_rng(0)
    commands = rng.uniform(-params.herder_speed, params.herder_speed, (1, 10, 2))
    sim = BatchSim.sample(params, 10, 100, 3, [0], max_steps=ENDLESS)
    oracle = O.OracleSim(BatchSim.sample(params, 10, 100, 3, [0], max_steps=ENDLESS))

    def new() -> None:
        sim.step(commands)
        selection.select_targets(sim.herders, sim.targets, params)

    def old() -> None:
        oracle.step(commands, np.array([0]))
        O.select_targets(oracle.herders, oracle.targets, params)

    o, n = paired(old, new, seconds, repeats)
    return {"old_us": 1e6 * o, "new_us": 1e6 * n, "ratio": o / n}


def driving_batch_row(params, seconds, repeats, envs: int = 4096) -> dict:
    training = load_training()
    batch = DrivingBatch(envs, params, training, np.random.default_rng(0))
    batch.reset()
    actions = np.random.default_rng(1).uniform(-8.0, 8.0, (envs, 2))

    kernel_step = dynamics.step

    def new() -> None:
        batch.step(actions)

    def old() -> None:
        dynamics.step = O.step  # DrivingBatch.step through the numpy oracle
        try:
            batch.step(actions)
        finally:
            dynamics.step = kernel_step

    old, new = paired(old, new, seconds, repeats)
    return {"envs": envs, "old_steps_per_s": envs / old, "new_steps_per_s": envs / new, "ratio": old / new}


START = (
    "import time; t0 = time.perf_counter()\n"
    "from shepherd_core.params import load_params\n"
    "from shepherd_core.sim import BatchSim\n"
    "from shepherd_core.rollout import run_batch\n"
    "from shepherd_core.controllers.policy import load_policy\n"
    "from shepherd_core.paths import default_model_path\n"
    "p = load_params(); sim = BatchSim.sample(p, 10, 100, 3, [0], max_steps=1)\n"
    "run_batch(sim, load_policy(default_model_path()))\n"
    "print(time.perf_counter() - t0)\n"
)


def start_row() -> dict:
    """Wall time of a fresh process's first closed-loop step, cold cache vs warm cache (median of 3)."""

    def run(env: dict) -> float:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", START], env=env, check=True, capture_output=True)
        return time.perf_counter() - t0

    warm = [run(dict(os.environ)) for _ in range(3)]
    cold = []
    for _ in range(2):
        with tempfile.TemporaryDirectory() as d:
            cold.append(run(dict(os.environ, NUMBA_CACHE_DIR=d)))
    return {"cold_s": float(np.median(cold)), "warm_s": float(np.median(warm))}


def write_markdown(path: Path, record: dict) -> None:
    m, r = record["machine"], record["results"]
    c1, c2, c5 = r["closed_loop_10h100t"], r["two_cores"], r["closed_loop_50h500t"]
    w, d, s = r["world_step"], r["driving_batch"], r["start"]
    lines = [
        "# Core benchmark: compiled kernels (new) vs the numpy oracle (old)",
        "",
        f"Command: `{record['command']}`  ",
        f"Machine: {m['cpu']}, {m['usable_cores']} usable / {m['cpu_count']} logical cores, load average at start "
        f"{m['load_avg_at_start']} (shared with other jobs), nice {m['nice']}; Python {m['python']}, NumPy "
        f"{m['numpy']}, numba {record['numba']}.  ",
        f"Medians of {record['repeats']} repeats of ~{record['seconds_per_repeat']} s after a "
        "warm-up; old and new in the same run; "
        "episodes never finish while timed. The policy is the committed model in the inference kernel.",
        "",
        "| what | old (numpy) | new (kernels) | old / new | target |",
        "|---|---:|---:|---:|---|",
        f"| closed loop 10H-100T C=3, policy, 1 process (chunk {c1['batch']}), us per episode step | "
        f"{c1['old_us']:.1f} | {c1['new_us']:.1f} | {c1['ratio']:.1f}x | |",
        f"| closed loop 10H-100T C=3, policy, 2 cores ({c2['faster']}), us per episode step | "
        f"{c2['old_processes_us']:.1f} | {min(c2['processes_us'], c2['threads_us']):.1f} "
        f"| {c2['ratio']:.1f}x | <= 30 |",
        f"| closed loop 50H-500T C=5, policy, 1 process (chunk {c5['batch']}), us per episode step | "
        f"{c5['old_us']:.0f} | {c5['new_us']:.0f} | {c5['ratio']:.1f}x | <= 300 |",
        f"| world node step, one 10H-100T C=3 episode (BatchSim.step + selection), us | {w['old_us']:.0f} | "
        f"{w['new_us']:.1f} | {w['ratio']:.0f}x | <= 50 |",
        f"| 1H-1T training env, DrivingBatch.step of {d['envs']} envs, env steps/s | {d['old_steps_per_s']:.3g} | "
        f"{d['new_steps_per_s']:.3g} | {d['ratio']:.1f}x | >= 1e6 |",
        "",
        f"2 cores, new: 2 worker processes x chunk 32 {c2['processes_us']:.1f} us per episode "
        "step; 2 numba threads on chunk 64 "
        f"{c2['threads_us']:.1f} us (1 thread on chunk 64: {c2['serial_chunk64_us']:.1f} us). Old on 2 cores: "
        "2 worker processes x chunk 32.",
        "",
        "First start of a process (imports, policy load, one closed-loop step of 10H-100T): "
        f"{s['cold_s']:.1f} s on a cold kernel cache "
        f"(empty NUMBA_CACHE_DIR: only the kernels that process uses are compiled), {s['warm_s']:.1f} s on a warm one.",
        "",
    ]
    path.write_text("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats per measurement (median reported)")
    parser.add_argument("--seconds", type=float, default=0.5, help="approximate wall time of one repeat")
    parser.add_argument("--out", default="results/core_benchmark", help="output path without extension")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.seconds <= 0:
        print("error: --repeats must be >= 1 and --seconds > 0", file=sys.stderr)
        return 2
    import numba
    import torch

    torch.set_num_threads(1)
    params = load_params()
    policy = load_policy(default_model_path())
    record = {
        "command": " ".join(["nice -n 10 python bench/core_steps.py", *(argv if argv is not None else sys.argv[1:])]),
        "machine": machine_info(),
        "numba": numba.__version__,
        "repeats": args.repeats,
        "seconds_per_repeat": args.seconds,
        "results": {},
    }
    res = record["results"]
    steps = [
        ("closed_loop_10h100t", lambda: closed_loop_row(params, policy, 10, 100, 3, 32, args.seconds, args.repeats)),
        (
            "two_cores",
            lambda: two_cores_row(params, policy, args.seconds, args.repeats, res["closed_loop_10h100t"]["new_us"]),
        ),
        ("closed_loop_50h500t", lambda: closed_loop_row(params, policy, 50, 500, 5, 8, args.seconds, args.repeats)),
        ("world_step", lambda: world_step_row(params, args.seconds, args.repeats)),
        ("driving_batch", lambda: driving_batch_row(params, args.seconds, args.repeats)),
        ("start", start_row),
    ]
    for key, fn in steps:
        res[key] = fn()
        print(key, {k: round(v, 3) if isinstance(v, float) else v for k, v in res[key].items()}, flush=True)
    out = ROOT / args.out if not Path(args.out).is_absolute() else Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(record, indent=2) + "\n")
    write_markdown(out.with_suffix(".md"), record)
    print(f"wrote {out.with_suffix('.md')} and {out.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
