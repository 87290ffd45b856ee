"""Where a ROS lockstep step's time goes: each piece of the step timed alone, the old path against the new.

One lockstep step is: the world steps the physics and serializes the SwarmState; DDS carries it
to every herder process; each process wakes up, parses it, selects targets, runs the policy,
encodes and publishes its answers; DDS carries them back; the world reads them and steps again.
This bench times the pieces that are Python/numba work, in one process, on the states of a real
episode (seed 0, the committed policy, random-walk herders so nothing finishes):

  world step       BatchSim.step (physics, metrics) of one episode
  serialize        old: SwarmState message object + rclpy serialization; new: conversions.swarm_state_cdr
  parse            conversions.swarm_arrays_cdr, once per herder process (old: once per herder node)
  decide           old: K x selection.single_herder_command (each herder node ran the whole
                   selection for itself); new: one selection.group_commands for the K herders of a process
    of which inference   the policy on K rows: K calls of one row (old) vs one call (new)
  encode           old: K x conversions.command_cdr; new: one conversions.herder_commands_cdr
  world intake     old: K x command_of_cdr; new: one herder_commands_of_cdr (per process)
  publishes        messages sent per step by all processes (old: 1 + N; new: 1 + P): the DDS cost
                   per publish to another process is results/dds_publish.md (82-96 us)

The rest of a step (DDS transport, wake-ups, the executor) is not Python work that can be timed
alone: ``--rate R`` (a measured lockstep steps/s, e.g. from bench/ros_lockstep.py) prints it as
1/R minus the critical path (world + one herder process + intake; the P processes run side by side).

Usage (repository root, after source scripts/env.sh):
  nice -n 10 python bench/step_breakdown.py [--repeats 7] [--out results/step_breakdown]
Writes OUT.md and OUT.json (medians over the repeats, microseconds per step).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from shepherd_core import registry
from shepherd_core.machine import machine_info
from shepherd_core.params import load_herding, load_params
from shepherd_core.paths import default_model_path
from shepherd_core.selection import group_commands, single_herder_command
from shepherd_core.sim import BatchSim

SCALES = {"10H-100T": (10, 100, 2), "100H-1000T": (100, 1000, 2)}  # N, M, herder processes P


def timed(fn, repeats: int, seconds: float = 0.3) -> float:
    """Median over ``repeats`` of the mean wall time of ``fn()`` over ~``seconds``, in us."""
    fn()
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        if time.perf_counter() - t0 > seconds / 4:
            break
        n *= 2
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(out)


def measure(n: int, m: int, procs: int, repeats: int) -> dict:
    from rclpy.serialization import serialize_message

    from shepherd_sim import conversions

    params = load_params()
    herding = load_herding()
    controller, _ = registry.make_controller("policy", params, default_model_path())
    sim = BatchSim.sample(params, n, m, 3, [0], max_steps=10**9)
    rng = np.random.default_rng(0)
    for _ in range(200):
        sim.step(rng.uniform(-8, 8, (1, n, 2)))
    k = n // procs
    rows = np.arange(k)
    active = np.ones(n, dtype=bool)
    state = conversions.SwarmArrays(0, 0, 200, 2.0, np.arange(n), active, sim.herders[0], sim.targets[0], 0.1)
    data = conversions.swarm_state_cdr(state)
    h, t, obst = state.herders[None], state.targets[None], sim.obstacles
    args = (controller, h, t, obst, params)
    obs_rows = np.concatenate((h[0, :k], t[0, :k], np.repeat(obst.centers[0, :1], k, axis=0)), axis=1)
    u = np.zeros((k, 2))
    commands = [conversions.command_cdr(0, u[j]) for j in range(k)]
    group = conversions.herder_commands_cdr(0, rows, u)
    step_u = rng.uniform(-8, 8, (1, n, 2))
    r = {
        "world step": (timed(lambda: sim.step(step_u), repeats),) * 2,
        "serialize": (
            timed(lambda: serialize_message(conversions.swarm_state_msg(state)), repeats),
            timed(lambda: conversions.swarm_state_cdr(state), repeats),
        ),
        "parse": (
            k * timed(lambda: conversions.swarm_arrays_cdr(data), repeats),
            timed(lambda: conversions.swarm_arrays_cdr(data), repeats),
        ),
        "decide": (
            timed(
                lambda: [
                    single_herder_command(j, *args, active=active[None], herding=herding, t=2.0) for j in range(k)
                ],
                repeats,
            ),
            timed(lambda: group_commands(rows, *args, None, active[None], herding, 2.0), repeats),
        ),
        "inference": (
            timed(lambda: [controller(obs_rows[j : j + 1]) for j in range(k)], repeats),
            timed(lambda: controller(obs_rows), repeats),
        ),
        "encode": (
            timed(lambda: [conversions.command_cdr(0, u[j]) for j in range(k)], repeats),
            timed(lambda: conversions.herder_commands_cdr(0, rows, u), repeats),
        ),
        "world intake": (
            procs * timed(lambda: [conversions.command_of_cdr(c) for c in commands], repeats),
            procs * timed(lambda: conversions.herder_commands_of_cdr(group), repeats),
        ),
    }
    out = {name: {"old_us": old, "new_us": new} for name, (old, new) in r.items()}
    out["publishes"] = {"old": 1 + n, "new": 1 + procs}
    crit = {
        v: sum(out[p][f"{v}_us"] for p in ("world step", "serialize", "parse", "decide", "encode", "world intake"))
        for v in ("old", "new")
    }
    out["critical path"] = {"old_us": crit["old"], "new_us": crit["new"]}
    out["setup"] = {"herders": n, "targets": m, "processes": procs, "herders_per_process": k}
    return out


def write_md(results: dict, path: Path, machine: dict, cmd: str) -> None:
    lines = [
        "# Where a lockstep step's time goes (Python/numba pieces, timed alone)",
        "",
        f"Command: `{cmd}`  ",
        f"Machine: {machine['cpu']}, {machine['usable_cores']} cores; load at start {machine['load_avg_at_start']}.  ",
        "Microseconds per step, medians of the repeats; old = the per-herder-node path of 0b4fb0b "
        "(each herder node parsed the state and ran the whole selection for itself, one TwistStamped "
        "per herder), new = one parse and one batched decision per herder process, one HerderCommands "
        "per process. Decide includes inference (shown on its own below it).",
        "",
    ]
    for scale, r in results.items():
        s = r["setup"]
        lines += [
            f"## {scale} C=3, {s['processes']} herder processes of {s['herders_per_process']}",
            "",
            "| piece | old [us] | new [us] | old / new |",
            "|---|---:|---:|---:|",
        ]
        for name in ("world step", "serialize", "parse", "decide", "inference", "encode", "world intake"):
            o, n = r[name]["old_us"], r[name]["new_us"]
            label = f"&nbsp;&nbsp;of which {name}" if name == "inference" else name
            lines.append(f"| {label} | {o:.1f} | {n:.1f} | {o / n:.1f}x |")
        c = r["critical path"]
        lines.append(
            f"| **critical path** (world + 1 process + intake) | {c['old_us']:.0f} | {c['new_us']:.0f} | "
            f"{c['old_us'] / c['new_us']:.1f}x |"
        )
        p = r["publishes"]
        lines += [f"| publishes per step (DDS, 82-96 us each) | {p['old']} | {p['new']} | |", ""]
    path.with_suffix(".md").write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", default="results/step_breakdown")
    args = ap.parse_args(argv)
    machine = machine_info()
    results = {}
    for scale, (n, m, procs) in SCALES.items():
        results[scale] = measure(n, m, procs, args.repeats)
        print(scale, json.dumps({k: v for k, v in results[scale].items()}, indent=None))
    out = Path(args.out)
    out.with_suffix(".json").write_text(json.dumps({"machine": machine, "results": results}, indent=2) + "\n")
    write_md(results, out, machine, "nice -n 10 python bench/step_breakdown.py " + " ".join(argv or []))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
