"""What the critic's extra epochs cost a quick-preset update: its wall time, and each network's sequence of steps.

The quick preset's update (16,384 rows: 16 minibatches of 1024, 4 actor epochs, fused Adam, the critic's steps
in the worker thread) on ``update_profile.setup``'s synthetic rollout, 1 torch thread, with the critic's
epochs 4 (the actor's) and 6 alternating; the first round is a warm-up. Prints the medians over the rounds
of the update's wall, and of the actor's and the critic's sequences (wall and thread CPU, ms).

  python experiments/training/critic_epochs_cost.py [--rounds 10] [--epochs 4 6]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "speed"))

from update_profile import setup  # noqa: E402

from shepherd_core.learn import update as U  # noqa: E402


def timed(fn: Callable[..., Any], name: str, out: dict[str, tuple[float, float]]) -> Callable[..., Any]:
    """``fn`` with its wall and thread CPU time (ms) put into ``out[name]``."""

    def wrapper(*args: Any) -> Any:
        t, c = time.perf_counter(), time.thread_time()
        result = fn(*args)
        out[name] = ((time.perf_counter() - t) * 1e3, (time.thread_time() - c) * 1e3)
        return result

    return wrapper


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=10, help="rounds of every variant (the first is a warm-up)")
    ap.add_argument("--epochs", type=int, nargs="+", default=[4, 6], help="the critic's epochs to compare")
    args = ap.parse_args()
    agent, opt, cfg, batch, flat = setup()
    cfg = dataclasses.replace(cfg, num_steps=64, num_minibatches=16)  # the quick preset's 16,384-row update
    rows = cfg.batch_size
    batch = U.RolloutBatch(*(t[:rows] for t in (batch.obs, batch.act, batch.logp, batch.adv, batch.ret, batch.acting)))
    pieces: dict[str, tuple[float, float]] = {}
    U._actor_epochs = timed(U._actor_epochs, "actor", pieces)
    U._critic_epochs = timed(U._critic_epochs, "critic", pieces)
    runs: dict[int, list[tuple[float, ...]]] = {e: [] for e in args.epochs}
    for r in range(args.rounds):
        for epochs in args.epochs if r % 2 == 0 else args.epochs[::-1]:
            t = time.perf_counter()
            U.ppo_update(agent, opt, dataclasses.replace(cfg, critic_epochs=epochs), batch, 0.01, flat)
            wall = (time.perf_counter() - t) * 1e3
            if r > 0:
                runs[epochs].append((wall, *pieces["actor"], *pieces["critic"]))
    print(f"quick-preset update, {rows} rows, medians of {args.rounds - 1} rounds (ms)")
    for epochs, values in runs.items():
        m = [statistics.median(c) for c in zip(*values)]
        print(
            f"critic epochs {epochs}: update {m[0]:.0f}; actor's steps wall {m[1]:.0f} (CPU {m[2]:.0f}), "
            f"critic's wall {m[3]:.0f} (CPU {m[4]:.0f})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
