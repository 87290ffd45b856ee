"""PPO updates of the fast preset (``scripts/train --preset fast``; ``--preset quick``: that one) by rollout path,
torch threads and critic thread, alternating.

Variants: ``--rollout torch`` (the torch modules' forward and torch's noise) and ``--rollout kernel`` (the
inference kernel's forward, numpy's noise), each with ``--torch-threads`` 1 and 2 (the torch threads serve the
update's minibatch forward, backward and Adam, and the torch rollout's forward; the kernel and the env are one
thread) and the critic in the trainer's thread, and each with 1 torch thread and ``--critic-thread true`` (the
critic's minibatch passes in a second thread: the same bits), and the kernel rollout with both (four threads on
a 2-core machine). Each round runs every
variant once, in an order that rotates from round to round: the trainer itself
(``shepherd_core.learn.ppo.train`` on ``preset(PRESET)``, the packaged YAMLs) for 1 + ``--updates`` updates in a
temporary run directory. Two timestamps per update, taken where the trainer calls ``gae`` (the rollout is done)
and ``Logger.flush`` (the update is done), split each update into its rollout (env steps, forward passes,
buffers: from the previous flush to gae) and its update (GAE, the epochs of minibatches, the progress row: gae
to flush); process CPU time is read at the same points. The first update of a run (numba and torch warm-up) is
not counted; a run's figure is the median over its counted updates, a variant's the median over the rounds.
``--total-steps`` is set to the updates run, which only changes the annealing's slope, not the work per update;
no checkpoint is saved before the last update's flush.

Usage (repository root, after source scripts/env.sh):
  nice -n 19 python bench/training_rollout_ab.py [--preset fast] [--updates 4] [--rounds 3]
      [--out runs/training_rollout_ab]
Writes OUT.md and OUT.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import shlex
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from breakdown_timers import write_outputs  # noqa: E402
from shepherd_core.learn import ppo, run_files  # noqa: E402
from shepherd_core.learn.ppo_config import preset  # noqa: E402
from shepherd_core.machine import machine_info  # noqa: E402
from shepherd_core.params import load_params, load_tracking, load_training  # noqa: E402

VARIANTS = [  # (rollout, torch threads, critic thread)
    ("torch", 1, False),
    ("kernel", 1, False),
    ("torch", 2, False),
    ("kernel", 2, False),
    ("torch", 1, True),
    ("kernel", 1, True),
    ("kernel", 2, True),
]


class Marks:
    """(label, wall, cpu) at each gae call and each progress row of a run."""

    def __init__(self) -> None:
        self.marks: list[tuple[str, float, float]] = []
        self._undo: list[tuple[Any, str, Any]] = []

    def hook(self, owner: Any, attr: str, label: str) -> None:
        original = getattr(owner, attr)

        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if label == "rollout done":
                self.marks.append((label, time.perf_counter(), time.process_time()))
            out = original(*args, **kwargs)
            if label == "update done":
                self.marks.append((label, time.perf_counter(), time.process_time()))
            return out

        self._undo.append((owner, attr, original))
        setattr(owner, attr, wrapper)

    def unhook(self) -> None:
        for owner, attr, original in reversed(self._undo):
            setattr(owner, attr, original)
        self._undo = []

    def updates(self) -> list[dict[str, float]]:
        """Per update after the first: rollout, update and total wall and CPU seconds."""
        rows = []
        done = [m for m in self.marks if m[0] == "update done"]
        gaes = [m for m in self.marks if m[0] == "rollout done"]
        for k in range(1, len(done)):
            prev, g, end = done[k - 1], gaes[k], done[k]
            rows.append(
                {
                    "rollout_s": g[1] - prev[1],
                    "update_s": end[1] - g[1],
                    "total_s": end[1] - prev[1],
                    "rollout_cpu_s": g[2] - prev[2],
                    "update_cpu_s": end[2] - g[2],
                    "total_cpu_s": end[2] - prev[2],
                }
            )
        return rows


def run_variant(
    rollout: str, threads: int, critic: bool, updates: int, run_dir: Path, name: str = "fast"
) -> list[dict[str, float]]:
    """The counted updates of one run of preset ``name`` with ``rollout``, ``threads`` torch threads and ``critic``
    (the critic thread)."""
    config = preset(name)
    config = dataclasses.replace(
        config,
        rollout=rollout,
        torch_threads=threads,
        critic_thread=critic,
        total_steps=(1 + updates) * config.batch_size,
        checkpoint_every=1000,
    )
    params, training = load_params(), load_training()
    tracking = load_tracking() if params.unicycle else None
    marks = Marks()
    marks.hook(ppo, "gae", "rollout done")
    marks.hook(run_files.Logger, "flush", "update done")
    try:
        ppo.train(config, run_dir, params, training, progress=False, tracking=tracking)
    finally:
        marks.unhook()
    return marks.updates()


def variant_name(rollout: str, threads: int, critic: bool) -> str:
    """E.g. ``kernel, 1 thread, critic thread``."""
    return f"{rollout}, {threads} thread{'s' if threads > 1 else ''}" + (", critic thread" if critic else "")


def median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def summarize(runs: list[dict[str, Any]], steps: int) -> dict[str, dict[str, Any]]:
    """Per variant: the median over rounds of each run's median per update, and every run's medians."""
    out: dict[str, dict[str, Any]] = {}
    for rollout, threads, critic in VARIANTS:
        name = variant_name(rollout, threads, critic)
        mine = [r for r in runs if (r["rollout"], r["threads"], r["critic_thread"]) == (rollout, threads, critic)]
        if not mine:
            continue
        per_run = [{k: median([u[k] for u in r["updates"]]) for k in r["updates"][0]} for r in mine]
        med = {k: median([p[k] for p in per_run]) for k in per_run[0]}
        out[name] = {
            "rollout": rollout,
            "threads": threads,
            "critic_thread": critic,
            "median": med,
            "per_run": per_run,
            "env_steps_per_s": steps / med["total_s"],
            "env_steps_per_s_per_run": [steps / p["total_s"] for p in per_run],
        }
    return out


def markdown(res: dict[str, dict[str, Any]], info: dict[str, Any], machine: dict[str, Any], command: str) -> list[str]:
    lines = [
        f"# PPO updates of the {info['preset']} preset: rollout torch vs kernel, torch threads 1 vs 2, "
        "the critic thread",
        "",
        f"- command: `{command}`",
        f"- machine: {machine['cpu']}, {machine['cpu_count']} cores ({machine['usable_cores']} usable), load at "
        f"start {machine['load_avg_at_start'][0]:.2f}, nice {machine['nice']}; torch {machine['torch']}, "
        f"numba {machine['numba']}",
        f"- preset {info['preset']}: {info['num_envs']} envs x {info['num_steps']} steps = {info['batch_size']} "
        f"env steps per update, {info['update_epochs']} epochs x {info['num_minibatches']} minibatches of "
        f"{info['minibatch_size']}",
        f"- {info['rounds']} rounds, each variant once per round (rotating order), {info['updates']} counted updates "
        "per run after a warm-up update; medians over the rounds of each run's median",
        "",
        "| rollout | torch threads | critic thread | rollout ms | update ms | total ms per update | env steps/s | "
        "CPU s per update | CPU/wall (update) | runs' totals ms | runs' CPU/wall (update) |",
        "|---|---:|---|---:|---:|---:|---:|---:|---:|---|---|",
    ]
    for v in res.values():
        m = v["median"]
        totals = ", ".join(f"{p['total_s'] * 1e3:.0f}" for p in v["per_run"])
        shares = ", ".join(f"{p['update_cpu_s'] / p['update_s']:.2f}" for p in v["per_run"])
        lines.append(
            f"| {v['rollout']} | {v['threads']} | {'yes' if v['critic_thread'] else 'no'} | "
            f"{m['rollout_s'] * 1e3:.0f} | {m['update_s'] * 1e3:.0f} | "
            f"{m['total_s'] * 1e3:.0f} | {v['env_steps_per_s']:.0f} | {m['total_cpu_s']:.2f} | "
            f"{m['update_cpu_s'] / m['update_s']:.2f} | {totals} | {shares} |"
        )
    lines += [
        "",
        "A run's CPU/wall well below its threads means it shared the cores with another process (the",
        "benchmark runs niced): its wall time is not the variant's; the medians over the rounds discount such runs",
        "while they are a minority.",
    ]
    base = next(iter(res.values()))
    lines += ["", f"Against {next(iter(res))} (total ms per update):", ""]
    for name, v in res.items():
        lines.append(f"- {name}: {base['median']['total_s'] / v['median']['total_s']:.2f}x")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--preset", choices=("fast", "quick"), default="fast", help="the preset timed (default fast)")
    parser.add_argument("--updates", type=int, default=4, help="updates counted per run after the warm-up update")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of every variant")
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="torch threads to measure (default 1 2)")
    parser.add_argument(
        "--no-critic-thread", dest="critic_thread", action="store_false", help="leave out the critic-thread variants"
    )
    parser.add_argument("--out", type=Path, default=Path("runs/training_rollout_ab"), help="writes OUT.md, OUT.json")
    args = parser.parse_args(argv)
    command = "nice -n 19 python bench/training_rollout_ab.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    machine = machine_info()
    variants = [v for v in VARIANTS if v[1] in args.threads]
    if not args.critic_thread:
        variants = [v for v in variants if not v[2]]
    runs = []
    for r in range(args.rounds):
        order = variants[r % len(variants) :] + variants[: r % len(variants)]
        for rollout, threads, critic in order:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                updates = run_variant(rollout, threads, critic, args.updates, Path(tmp), args.preset)
                print(
                    f"round {r + 1}: {variant_name(rollout, threads, critic)}: "
                    + ", ".join(f"{u['total_s'] * 1e3:.0f}" for u in updates)
                    + f" ms per update ({time.perf_counter() - t0:.0f} s in all)",
                    file=sys.stderr,
                )
            runs.append(
                {"round": r, "rollout": rollout, "threads": threads, "critic_thread": critic, "updates": updates}
            )
    config = preset(args.preset)
    info = dataclasses.asdict(config)
    info.update(
        preset=args.preset,
        batch_size=config.batch_size,
        minibatch_size=config.minibatch_size,
        rounds=args.rounds,
        updates=args.updates,
    )
    res = summarize(runs, config.batch_size)
    record = {
        "command": command.strip(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": machine,
        "torch_threads_after": torch.get_num_threads(),
        "config": info,
        "result": res,
        "runs": runs,
    }
    write_outputs(args.out, markdown(res, info, machine, command.strip()), record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
