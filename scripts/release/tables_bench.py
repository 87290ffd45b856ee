"""Tables of timings (benchmarks: this CPU's, never the same twice), the fast training preset and
the realtime runs through simulated motion capture."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


import records as r
from tables_paper import sources


def md_json(stem: str, base: str) -> str:
    """Links to a benchmark's table and its JSON record."""
    return f"{r.link(stem + '.md', base=base)}, {r.link(stem + '.json', base=base)}"


def cpu(rec: dict[str, Any]) -> str:
    """The CPU a benchmark record names ('AMD EPYC, 2 cores')."""
    m = rec.get("machine") or (rec.get("machines") or [{}])[0]
    return f"{m.get('cpu', '?')}, {m.get('cpu_count', '?')} cores" if m else "not recorded"


def kernel_row(base: str) -> list[str]:
    rec = r.json_file("results/policy_kernel_ab.json")
    rows = {x["what"]: x for x in rec["rows"]}
    one, many = rows["single row (herder node)"], [x for x in rec["rows"] if x["what"].startswith("batch of ")]
    loop10, loop50 = rows["closed loop 10H-100T C=3, chunk 32"], rows["closed loop 50H-500T C=5, chunk 8"]
    figure = (
        f"1 row {one['new']:.1f} us (TorchScript {one['old']:.0f} us); "
        f"batched {min(x['new'] for x in many):.2f}-{max(x['new'] for x in many):.2f} us per row; "
        f"closed loop 10H-100T {loop10['new']:.1f} us per episode step ({loop10['old']:.1f}), "
        f"50H-500T {loop50['new']:.0f} us ({loop50['old']:.0f})"
    )
    return [
        "policy inference kernel against the TorchScript call",
        cpu(rec),
        figure,
        md_json("results/policy_kernel_ab", base),
    ]


def inference_row(base: str) -> list[str]:
    rec = r.json_file("results/policy_inference.json")["results"]
    figure = (
        f"kernel, 1 row {1000 * rec['single']['median_ms']:.1f} us median; "
        f"TorchScript module {1000 * rec['module']['median_ms']:.0f} us; "
        f"vortex {1000 * rec['vortex']['median_ms']:.0f} us"
    )
    return [
        "inference per herder step",
        cpu(r.json_file("results/policy_inference.json")),
        figure,
        md_json("results/policy_inference", base),
    ]


def core_row(base: str) -> list[str]:
    rec = r.json_file("results/core_benchmark.json")
    res = rec["results"]
    figure = (
        f"10H-100T closed loop {res['closed_loop_10h100t']['new_us']:.1f} us per episode step "
        f"(numpy oracle {res['closed_loop_10h100t']['old_us']:.0f}), "
        f"{res['two_cores']['processes_us']:.1f} us on 2 cores; "
        f"50H-500T C=5 {res['closed_loop_50h500t']['new_us']:.0f} us; "
        f"world step {res['world_step']['new_us']:.0f} us; "
        f"process start {res['start']['warm_s']:.1f} s warm, {res['start']['cold_s']:.1f} s cold"
    )
    return ["compiled core against its numpy oracle", cpu(rec), figure, md_json("results/core_benchmark", base)]


def compile_row(base: str) -> list[str]:
    rec = r.json_file("results/compile_cost.json")
    new = rec["median_s"]["new"]
    return [
        "kernel compile (`python -m shepherd_core.kernels --warm`)",
        cpu(rec),
        f"{new['cold']:.1f} s cold, {new['warm']:.1f} s warm",
        md_json("results/compile_cost", base),
    ]


def fleet_runs() -> tuple[dict[str, Any], dict[str, Any]]:
    return r.json_file("results/fleet_speed/old.json")["runs"], r.json_file("results/fleet_speed/new.json")["runs"]


def fleet_row(base: str) -> list[str]:
    old, new = fleet_runs()

    def pair(key: str, field: str, digits: int = 0) -> str:
        return (
            f"{new[key][field]:.{digits}f} (old {old[key][field]:.{digits}f})"
            if key in old
            else f"{new[key][field]:.{digits}f}"
        )

    figure = (
        f"lockstep steps/s: 10H-100T {pair('10h_lockstep', 'steps_per_s')}, "
        f"main job with recorder {pair('10h_main_job', 'steps_per_s')}, "
        f"100H-1000T {pair('100h_lockstep', 'steps_per_s')}; "
        f"realtime 10H-100T p99 {pair('10h_realtime', 'latency_ms_p99', 1)} ms, "
        f"with 2 CPU burners {pair('10h_realtime_burners', 'latency_ms_p99', 1)} ms"
    )
    rec = r.json_file("results/fleet_speed/new.json")
    return [
        "ROS fleet speed, per-process answering against per-herder nodes (0b4fb0b)",
        cpu(rec) if "machine" in rec else "AMD EPYC, 2 cores",
        figure,
        f"{r.link('results/fleet_speed.md', base=base)}, {r.link('results/fleet_speed/old.json', base=base)}, "
        f"{r.link('results/fleet_speed/new.json', base=base)}",
    ]


def step_row(base: str) -> list[str]:
    rec = r.json_file("results/step_breakdown.json")
    res = rec["results"]
    parts = [
        f"{k} {v['critical path']['old_us']:.0f} -> {v['critical path']['new_us']:.0f} us, "
        f"{v['publishes']['old']} -> {v['publishes']['new']} publishes"
        for k, v in res.items()
    ]
    return [
        "where a lockstep step's time goes (critical path)",
        cpu(rec),
        "; ".join(parts),
        md_json("results/step_breakdown", base),
    ]


def ros_row(base: str) -> list[str]:
    rec = r.json_file("results/ros_benchmark.json")
    figure = ", ".join(
        f"{k} {v['steps_per_s']:.0f} steps/s" for k, v in rec["results"].items() if k.startswith("lockstep")
    )
    return [
        "ROS lockstep 10H-100T per executor (one herder node each)",
        cpu(rec),
        figure,
        md_json("results/ros_benchmark", base),
    ]


def dds_row(base: str) -> list[str]:
    rec = r.json_file("results/dds_publish.json")
    rows = {(x["message"], x["reliability"], x["readers"]): x["median_us"] for x in rec["rows"]}
    figure = (
        f"TwistStamped {rows[('TwistStamped', 'RELIABLE', 1)]:.0f} us median with a reader "
        f"({rows[('TwistStamped', 'RELIABLE', 0)]:.0f} without); "
        f"10H-100T SwarmState {rows[('SwarmState', 'RELIABLE', 1)]:.0f} us ({rows[('SwarmState', 'RELIABLE', 0)]:.0f})"
    )
    return [
        "one rclpy publish, reader in another process",
        cpu(rec),
        figure,
        md_json("results/dds_publish", base),
    ]


def training_row(base: str) -> list[str]:
    rec = r.json_file("results/training_throughput.json")
    s = rec["summary"]
    figure = (
        f"ours as trained {s['ours_as_trained']['median_steps_per_s']:.0f} env steps/s "
        f"({s['ours_as_trained']['median_ratio_to_sb3']:.1f}x Stable-Baselines3 {rec['sb3']}), "
        f"with Table II's layout {s['ours_table_ii']['median_steps_per_s']:.0f}"
    )
    return ["PPO training throughput", cpu(rec), figure, md_json("results/training_throughput", base)]


def bag_rows(base: str) -> list[list[str]]:
    bag = r.json_file("results/bag_writer.json")
    ex = r.json_file("results/recorder_executor.json")
    return [
        [
            "MCAP bag writer, 10H-100T states",
            bag["machine"],
            ", ".join(f"{k} {v['msgs_per_s']:.0f} msgs/s" for k, v in bag["results"].items()),
            r.link("results/bag_writer.json", base=base),
        ],
        [
            "recorder subscription per executor",
            f"{ex['cpus']} cores",
            ", ".join(f"{k} {100 * v['fraction']:.0f}% received" for k, v in ex["results"].items()),
            r.link("results/recorder_executor.json", base=base),
        ],
    ]


def training_breakdown_row(base: str) -> list[str]:
    rec = r.json_file("results/training_breakdown.json")
    res = rec["result"]
    share = res["median_s_per_update"]
    total = share["total"]
    top = sorted((k for k in share if k not in ("total", "cpu")), key=lambda k: -share[k])[:3]
    plain = res["env_steps_per_update"] / res["uninstrumented_s_per_update"]
    figure = (
        f"timed in one thread: {res['env_steps_per_s']:.0f} env steps/s (CPU/wall {res['cpu_over_wall']:.2f}); "
        + ", ".join(f"{k} {100 * share[k] / total:.0f}%" for k in top)
        + f" of a {total:.2f} s update; the preset without timers {plain:.0f} env steps/s "
        f"(CPU/wall {res['uninstrumented_cpu_over_wall']:.2f})"
    )
    return [
        "one PPO update of `--preset fast`, piece by piece",
        cpu(rec),
        figure,
        md_json("results/training_breakdown", base),
    ]


def evaluator_breakdown_row(base: str) -> list[str]:
    rec = r.json_file("results/evaluator_breakdown.json")
    res = rec["result"]
    loop, e2e = res["loop"], res["e2e"]
    top = ("inference", "selection + observation", "dynamics + metrics")
    figure = (
        f"10H-100T loop {loop['loop total']:.1f} us per episode step ("
        + ", ".join(f"{k} {loop[k]:.1f}" for k in top)
        + f"); 1000 episodes end to end {e2e['wall_s']:.1f} s wall, "
        f"{res['overhead']['e2e_wall_us_per_episode_step']:.1f} us per episode step"
    )
    return [
        "one evaluator episode step, piece by piece",
        cpu(rec),
        figure,
        md_json("results/evaluator_breakdown", base),
    ]


def evaluator_throughput_row(base: str) -> list[str]:
    rec = r.json_file("results/evaluator_throughput.json")
    med, us = rec["median_s"], rec["us_per_episode_step"]
    big = r.json_file("results/evaluator_throughput_100h.json")
    figure = (
        f"1000 episodes 10H-100T C=3, `scripts/evaluate --workers 2` start to exit: {med['new']:.1f} s "
        f"({us['new']:.1f} us per episode step) against {med['old']:.1f} s ({us['old']:.1f}) of "
        f"{rec['old_commit'][:7]}, {rec['ratio_new_to_old']:.2f}x; 20 episodes 100H-1000T "
        f"{big['median_s']['new']:.1f} s against {big['median_s']['old']:.1f} s, {big['ratio_new_to_old']:.2f}x; "
        "records identical"
    )
    links = f"{md_json(EVAL_AB, base)}, {md_json(EVAL_AB + '_100h', base)}"
    return ["evaluator end to end, an older tree against this one", cpu(rec), figure, links]


EVAL_AB = "results/evaluator_throughput"


def training_rollout_row(base: str) -> list[str]:
    rec = r.json_file("results/training_rollout_ab.json")
    res = rec["result"]
    parts = [f"{k} {v['env_steps_per_s']:.0f}" for k, v in res.items()]
    figure = "`--preset fast` env steps/s incl. updates: " + ", ".join(parts)
    title = "PPO trainer by rollout path (inference kernel or torch), torch threads and critic thread"
    return [title, cpu(rec), figure, md_json(ROLLOUT_AB, base)]


ROLLOUT_AB = "results/training_rollout_ab"


def benchmarks(base: str) -> str:
    rows = [
        kernel_row(base),
        inference_row(base),
        core_row(base),
        compile_row(base),
        fleet_row(base),
        step_row(base),
        ros_row(base),
        dds_row(base),
        training_row(base),
        training_breakdown_row(base),
        evaluator_breakdown_row(base),
        evaluator_throughput_row(base),
        training_rollout_row(base),
        *bag_rows(base),
    ]
    return r.table(["what", "CPU", "figure", "record"], rows)


def core_benchmark(base: str) -> str:
    rec = r.json_file("results/core_benchmark.json")
    res = rec["results"]
    rows = [
        [
            "closed loop 10H-100T C=3 (one process)",
            f"{res['closed_loop_10h100t']['old_us']:.1f} us",
            f"{res['closed_loop_10h100t']['new_us']:.1f} us",
            f"{res['closed_loop_10h100t']['ratio']:.1f}x",
        ],
        [
            "closed loop 10H-100T C=3, 2 cores (processes)",
            f"{res['two_cores']['old_processes_us']:.1f} us",
            f"{res['two_cores']['processes_us']:.1f} us",
            f"{res['two_cores']['ratio']:.1f}x",
        ],
        [
            "closed loop 50H-500T C=5",
            f"{res['closed_loop_50h500t']['old_us']:.0f} us",
            f"{res['closed_loop_50h500t']['new_us']:.0f} us",
            f"{res['closed_loop_50h500t']['ratio']:.1f}x",
        ],
        [
            "world node step 10H-100T",
            f"{res['world_step']['old_us']:.0f} us",
            f"{res['world_step']['new_us']:.0f} us",
            f"{res['world_step']['ratio']:.1f}x",
        ],
        [
            "training env, 4096 envs",
            f"{res['driving_batch']['old_steps_per_s']:.2e} steps/s",
            f"{res['driving_batch']['new_steps_per_s']:.2e} steps/s",
            f"{res['driving_batch']['ratio']:.2f}x",
        ],
        [
            "process start (import + kernels)",
            "",
            f"{res['start']['warm_s']:.1f} s warm cache, {res['start']['cold_s']:.1f} s cold",
            "",
        ],
    ]
    return (
        r.table(["per episode step", "numpy oracle", "compiled kernels", "speed-up"], rows)
        + f"\n\n{cpu(rec)}; "
        + sources(base, "results/core_benchmark.json")
    )


QUICK = ("quick_s1", "quick_s2", "quick_s3")
FAST = (*QUICK, "fast_amd_s3")


def _steps_per_s(run: str) -> float:
    """The run's env steps/s at its last progress row (env steps over training wall)."""
    last = r.csv_rows(f"results/training/{run}/progress.csv")[-1]
    return float(last["env_steps"]) / float(last["wall_s"])


def fast_preset(base: str) -> str:
    rows, quick = [], []
    for run in FAST:
        t = r.json_file(f"results/training/{run}/time_to_99.json")
        cfg = r.json_file(f"results/training/{run}/config.json")
        first = t["first"]
        reached = f"{first['env_steps']:.2e} steps, **{first['train_wall_s']:.1f} s**" if first else "not reached"
        if run in QUICK and first:
            quick.append(first["train_wall_s"])
        rows.append(
            [
                r.link(f"results/training/{run}/", run, base),
                f"`scripts/train {' '.join(cfg['argv'])}`",
                cpu(t),
                f"{_steps_per_s(run):.0f}",
                reached,
            ]
        )
    table = r.table(["run", "command", "CPU", "env steps/s", "first snapshot at 99% of 200 held-out episodes"], rows)
    median = sorted(quick)[len(quick) // 2] if len(quick) == len(QUICK) else None
    return table + (
        f"\n\n`--preset quick`, median of {len(QUICK)} seeds: **{median:.1f} s** of training to 99%."
        if median is not None
        else f"\n\n`--preset quick`: {len(quick)} of {len(QUICK)} seeds reached 99%."
    )


MOCAP_LABEL = {"unicycle": "unicycle, 2.84 rad/s", "holonomic": "holonomic"}


def mocap_realtime(base: str) -> str:
    rows = []
    for model, label in MOCAP_LABEL.items():
        ref = r.episodes(f"results/mocap_realtime/evaluator_{model}/results.json")
        t = r.tg(ref) * 0.01
        rows.append(
            [
                label,
                "evaluator (no ROS, no mocap)",
                len(ref),
                f"{r.successes(ref)}/{len(ref)}",
                r.mean_std(t, 2),
                "-",
                "-",
                "-",
            ]
        )
        rows += [[label, *row] for row in r.md_rows(f"results/mocap_realtime/{model}.md")]
    header = [
        "herders",
        "pose latency",
        "episodes",
        "success",
        "t_g [s] (successful)",
        "pose age p50 / p99 [ms]",
        "dropped poses",
        "missed periods",
    ]
    records = [f"results/mocap_realtime/{m}.{ext}" for m in MOCAP_LABEL for ext in ("md", "json")] + [
        f"results/mocap_realtime/evaluator_{m}/results.json" for m in MOCAP_LABEL
    ]
    return r.table(header, rows) + "\n\n" + sources(base, *records)


TABLES: dict[str, Callable[[str], str]] = {
    "benchmarks": benchmarks,
    "core_benchmark": core_benchmark,
    "fast_preset": fast_preset,
    "mocap_realtime": mocap_realtime,
}


REALTIME_FAULTS = "experiments/reliability/data/realtime_faults_10h100t_60s.json"


def realtime_faults(base: str) -> str:
    """Realtime 10H-100T under injected command drops (bench/realtime_faults.py)."""
    rec = r.json_file(REALTIME_FAULTS)
    rows = [
        [
            f"{100 * row['drop_rate']:.0f}%",
            f"{row['success']}/{row['episodes']}",
            f"{100 * row['missed_fraction']:.2f}%",
            f"{row['latency_ms_p50_median']:.1f} / {row['latency_ms_p99_max']:.1f} ms",
            f"{100 * row['unanswered_fraction']:.1f}%",
            f"{100 * row['stale_fraction']:.3f}%",
        ]
        for row in rec["rows"]
    ]
    header = [
        "drop",
        "success (t_g <= 60 s)",
        "missed periods",
        "latency p50 / p99 (worst episode)",
        "unanswered",
        "stale",
    ]
    return r.table(header, rows) + "\n\n" + sources(base, REALTIME_FAULTS)


TABLES["realtime_faults"] = realtime_faults
