"""The inference kernel ("new") against the TorchScript module it replaced ("old"), in one run.

Old is the previous arithmetic exactly as the loader used to call it: the scripted module on
float32 rows, batches under 16 rows padded to 16 (``TorchReference``), 1 torch thread. Rows
(medians over ``--repeats``, old and new alternating, ratio old/new):
  single row            one (1, 6) call, the herder node's path, us per call;
  batch K               one (K, 6) call, us per row;
  closed loop           10H-100T C=3 (chunk 32) and 50H-500T C=5 (chunk 8) with the committed
                        policy, us per episode step (selection, observation, policy, BatchSim.step).
Writes results/policy_kernel_ab.json and .md; every row names the CPU model.

Usage (repository root, after source scripts/env.sh):
  nice -n 10 python bench/policy_kernel_ab.py [--repeats 7] [--seconds 0.5]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from core_steps import new_loop, paired  # noqa: E402
from shepherd_core.controllers.policy import load_policy, probe_observations  # noqa: E402
from shepherd_core.machine import machine_info  # noqa: E402
from shepherd_core.params import load_params  # noqa: E402
from shepherd_core.paths import default_model_path  # noqa: E402

PAD_ROWS = 16  # the previous loader padded smaller batches to this (MKL's small-batch kernels differ)
BATCHES = (10, 100, 1000, 10000)
LOOPS = ((10, 100, 3, 32), (50, 500, 5, 8))


class TorchReference:
    """The previous loader's call: the TorchScript module on float32, padded to PAD_ROWS rows."""

    def __init__(self, module) -> None:
        self.module = module

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        k = len(obs)
        if 0 < k < PAD_ROWS:
            obs = np.concatenate((obs, np.repeat(obs[:1], PAD_ROWS - k, axis=0)))
        with torch.no_grad():
            return self.module(torch.from_numpy(obs)).numpy()[:k].astype(float)


def row(what: str, unit: str, old: float, new: float) -> dict:
    return {"what": what, "unit": unit, "old": old, "new": new, "ratio": old / new}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seconds", type=float, default=0.5)
    parser.add_argument("--out", type=Path, default=Path("results/policy_kernel_ab"))
    args = parser.parse_args(argv)
    machine = machine_info()
    torch.set_num_threads(1)
    params = load_params()
    kernel = load_policy(default_model_path())
    torch_ref = TorchReference(kernel.module)
    obs = probe_observations(max(BATCHES), seed=11)
    rows = []
    old, new = paired(lambda: torch_ref(obs[:1]), lambda: kernel(obs[:1]), args.seconds, args.repeats)
    rows.append(row("single row (herder node)", "us per call", 1e6 * old, 1e6 * new))
    for k in BATCHES:
        old, new = paired(lambda: torch_ref(obs[:k]), lambda: kernel(obs[:k]), args.seconds, args.repeats)
        rows.append(row(f"batch of {k} rows", "us per row", 1e6 * old / k, 1e6 * new / k))
    for n, m, c, chunk in LOOPS:
        old, new = paired(
            new_loop(params, torch_ref, n, m, c, chunk),
            new_loop(params, kernel, n, m, c, chunk),
            args.seconds,
            args.repeats,
        )
        rows.append(
            row(
                f"closed loop {n}H-{m}T C={c}, chunk {chunk}",
                "us per episode step",
                1e6 * old / chunk,
                1e6 * new / chunk,
            )
        )
    command = "nice -n 10 python bench/policy_kernel_ab.py " + " ".join(sys.argv[1:] if argv is None else argv)
    record = {"command": command, "machine": machine, "repeats": args.repeats, "rows": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(record, indent=1) + "\n")
    args.out.with_suffix(".md").write_text(markdown(record))
    print(markdown(record))
    return 0


def markdown(record: dict) -> str:
    m = record["machine"]
    lines = [
        "# Policy inference: the kernel (new) against TorchScript (old)",
        "",
        f"Command: `{record['command']}`  ",
        f"CPU: **{m['cpu']}**, {m['usable_cores']} usable cores, load average at start {m['load_avg_at_start']}; "
        f"torch {m['torch']} (1 thread), numba {m['numba']}, numpy {m['numpy']}.  ",
        f"Medians of {record['repeats']} repeats, old and new alternating in the same run.",
        "",
        "| CPU | what | unit | old (TorchScript) | new (kernel) | old / new |",
        "|---|---|---|---:|---:|---:|",
    ]
    for r in record["rows"]:
        lines.append(
            f"| {m['cpu']} | {r['what']} | {r['unit']} | {r['old']:.3g} | {r['new']:.3g} | {r['ratio']:.2f}x |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
