"""Agreement of the ROS lockstep stack with the batch evaluator on the same seeded episodes.

``python -m shepherd_bringup.agreement --episodes 20 --out results/agreement`` runs the episodes
through the launcher (world + N herder processes, lockstep, no recording) and through
``scripts/evaluate``, then compares success, gathering step, final chi and mean herder path
length per seed; with ``--hold-s`` (the hold phase, :mod:`shepherd_core.hold`) also the hold
metrics. Tolerance: identical success, gathering step, steps, final chi and hold metrics, and a
relative path-length difference below 1e-9 (both paths run the same core on the same floats;
the policy pads single rows so a herder's action does not depend on batch size).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

from shepherd_core import registry
from shepherd_core.hold import HOLD_KEYS
from shepherd_core.paths import RUNS_DIR

PATH_RTOL = 1e-9


def extra_args(args: argparse.Namespace) -> list[str]:
    """The flags both runs take alike: herder model, target model, sensing radius, idle rule and its
    settings, hold phase."""
    cmd = ["--herder-model", args.herder_model] if args.herder_model else []
    cmd += ["--target-model", args.target_model] if args.target_model else []
    cmd += [] if args.sensing_radius is None else ["--sensing-radius", f"{args.sensing_radius!r}"]
    cmd += [] if args.herding_file is None else ["--herding-file", str(Path(args.herding_file).resolve())]
    cmd += ["--idle-behavior", args.idle_behavior] if args.idle_behavior else []
    return cmd + (["--hold-s", repr(args.hold_s)] if args.hold_s else [])


def run_ros(args: argparse.Namespace, out: Path) -> list[dict]:
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bringup.launcher",
        "--herders",
        str(args.herders),
        "--targets",
        str(args.targets),
        "--obstacles",
        str(args.obstacles),
        "--seed",
        str(args.seed),
        "--episodes",
        str(args.episodes),
        "--max-steps",
        str(args.max_steps),
        "--controller",
        args.controller,
        "--no-record",
        "--out",
        str(out),
    ]
    if args.model:
        cmd += ["--model", args.model]
    cmd += extra_args(args)
    subprocess.run(cmd, check=True)
    return [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines() if line.strip()]


def run_batch(args: argparse.Namespace, out: Path) -> list[dict]:
    controller = args.controller  # the evaluator and the ROS nodes name the controllers alike
    cmd = [
        sys.executable,
        "-m",
        "shepherd_core.evaluation.evaluate",
        "--herders",
        str(args.herders),
        "--targets",
        str(args.targets),
        "--obstacles",
        str(args.obstacles),
        "--seed",
        str(args.seed),
        "--episodes",
        str(args.episodes),
        "--max-steps",
        str(args.max_steps),
        "--controller",
        controller,
        "--out",
        str(out),
        "--no-progress",
    ]
    if args.model:
        cmd += ["--model", args.model]
    cmd += extra_args(args)
    subprocess.run(cmd, check=True)
    return json.loads((out / "results.json").read_text())["controllers"][controller]["episodes"]


def same(a: object, b: object) -> bool:
    """Equal values, NaN (metrics.jsonl) equal to null (results.json) and to NaN."""

    def norm(v: object) -> object:
        return None if isinstance(v, float) and math.isnan(v) else v

    return norm(a) == norm(b)


def compare(ros: list[dict], batch: list[dict]) -> list[dict]:
    """Per-seed comparison rows; ``agree`` is the verdict under the module's tolerance."""
    by_seed = {r["seed"]: r for r in batch}
    rows = []
    for r in ros:
        b = by_seed[r["seed"]]
        path_rel = abs(r["mean_path_length"] - b["mean_path_length"]) / max(abs(b["mean_path_length"]), 1e-12)
        hold = {k: (r.get(k), b.get(k)) for k in ("steps", *HOLD_KEYS)}
        agree = (
            r["success"] == b["success"]
            and r["gathering_step"] == b["gathering_step"]
            and r["final_chi"] == b["final_chi"]
            and path_rel < PATH_RTOL
            and all(same(x, y) for x, y in hold.values())
        )
        rows.append(
            {
                "seed": r["seed"],
                "ros_success": r["success"],
                "batch_success": b["success"],
                "ros_gathering_step": r["gathering_step"],
                "batch_gathering_step": b["gathering_step"],
                "ros_final_chi": r["final_chi"],
                "batch_final_chi": b["final_chi"],
                "path_rel_diff": path_rel,
                **{f"ros_{k}": v[0] for k, v in hold.items() if k != "steps"},
                **{f"batch_{k}": v[1] for k, v in hold.items() if k != "steps"},
                "agree": agree,
            }
        )
    return rows


def write_report(rows: list[dict], args: argparse.Namespace, out: Path) -> None:
    ok = sum(r["agree"] for r in rows)
    lines = [
        f"# ROS lockstep vs batch evaluator: {ok}/{len(rows)} episodes agree",
        "",
        f"- command: `python -m shepherd_bringup.agreement {' '.join(sys.argv[1:])}`",
        f"- {args.herders}H-{args.targets}T, C={args.obstacles}, seeds {args.seed}..{args.seed + args.episodes - 1}, "
        f"limit {args.max_steps} steps, controller {args.controller}, herders {args.herder_model or 'holonomic'}"
        + (f", sensing radius {args.sensing_radius:g}" if args.sensing_radius is not None else "")
        + f", idle rule {args.idle_behavior or 'herding.yaml'}, hold {args.hold_s:g} s",
        f"- tolerance: same success, gathering step, final chi, steps and hold metrics; path length relative "
        f"difference < {PATH_RTOL:g}",
        "",
        "| seed | success (ros/batch) | t_g step (ros/batch) | final chi (ros/batch) | path rel. diff | agree |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['seed']} | {r['ros_success']}/{r['batch_success']} | "
            f"{r['ros_gathering_step']}/{r['batch_gathering_step']} | "
            f"{r['ros_final_chi']:.3f}/{r['batch_final_chi']:.3f} | {r['path_rel_diff']:.1e} | {r['agree']} |"
        )
    (out / "agreement.md").write_text("\n".join(lines) + "\n")
    (out / "agreement.json").write_text(json.dumps(rows, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description="Compare the ROS lockstep stack with the batch evaluator on seeded episodes."
    )
    ap.add_argument("--herders", type=int, default=10)
    ap.add_argument("--targets", type=int, default=100)
    ap.add_argument("--obstacles", type=int, default=3)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-steps", type=int, default=30000)
    ap.add_argument("--controller", choices=registry.controller_names(), default="policy")
    ap.add_argument("--model", default=None)
    ap.add_argument("--herder-model", choices=("holonomic", "unicycle"), default=None)
    ap.add_argument("--target-model", choices=("points", "unicycle_robots"), default=None)
    ap.add_argument("--sensing-radius", type=float, default=None, help="xi, a.u. (default unlimited)")
    ap.add_argument("--idle-behavior", choices=registry.idle_rule_names(), default=None)
    ap.add_argument("--herding-file", default=None, help="idle-rule settings (default: herding.yaml)")
    ap.add_argument("--hold-s", type=float, default=0.0, help="s past t_g (the hold metrics are compared too)")
    ap.add_argument(
        "--out",
        type=Path,
        default=RUNS_DIR / "agreement",
        help="report directory (default runs/agreement)",
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = compare(run_ros(args, args.out / "ros"), run_batch(args, args.out / "batch"))
    write_report(rows, args, args.out)
    ok = sum(r["agree"] for r in rows)
    print(f"agreement: {ok}/{len(rows)} episodes agree (report {args.out / 'agreement.md'})")
    return 0 if ok == len(rows) and not any(math.isnan(r["path_rel_diff"]) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
