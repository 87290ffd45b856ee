"""Where the trainer's thread spends a quick-preset update when the critic's pass of each minibatch runs in
the worker thread (``update._in_step``, the per-minibatch layout ``learn/update.py`` keeps for an unfused
Adam), and each pass alone.

``update._in_step`` itself runs, with timers wrapped around the calls it makes in the trainer's thread: the
epoch's gather (``_epoch_rows``), the gradients' zeroing and the critic's submit, the actor's pass, the wait
for the critic's pass, the clip and the Adam step (the quick preset's fused Adam through
``optimizer.step()``). On ``update_profile.setup``'s synthetic 32,768-row rollout, 1 torch thread; the first
update is a warm-up, then ``--updates`` are timed.

  python experiments/speed/update_pieces.py [--updates 3]

Prints microseconds per minibatch of each piece, and of each network's pass alone (no other thread).
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import Future
from typing import Any, Callable

import torch
from update_profile import setup

from shepherd_core.learn import update as U

PIECES = ("gather", "zero + submit", "actor pass", "wait", "clip", "Adam step")


def timed(fn: Callable[..., Any], piece: str, totals: dict[str, float]) -> Callable[..., Any]:
    """``fn`` with its wall time added into ``totals[piece]``."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            totals[piece] += time.perf_counter() - t

    return wrapper


def timed_updates(work: U._Update, count: int) -> tuple[dict[str, float], float]:
    """``count`` runs of ``_in_step(work)`` (fresh shuffles each) with its pieces timed: (seconds per piece,
    seconds per update)."""
    totals = dict.fromkeys(PIECES, 0.0)
    pool, flat, opt = U.critic_thread(), work.flat, work.optimizer
    patches = [
        (U, "_epoch_rows", "gather"),
        (U, "_actor_pass", "actor pass"),
        (Future, "result", "wait"),
        (flat, "zero_grad", "zero + submit"),
        (pool, "submit", "zero + submit"),
        (flat, "clip", "clip"),
        (opt, "step", "Adam step"),
    ]
    saved = [(owner, name, owner.__dict__.get(name)) for owner, name, _ in patches]
    for owner, name, piece in patches:
        setattr(owner, name, timed(getattr(owner, name), piece, totals))
    try:
        t = time.perf_counter()
        for _ in range(count):
            work.perms = [torch.randperm(work.config.batch_size) for _ in range(work.config.update_epochs)]
            U._in_step(work)
        wall = (time.perf_counter() - t) / count
    finally:
        for owner, name, original in saved:
            if original is None:
                delattr(owner, name)  # an instance attribute over the class's method
            else:
                setattr(owner, name, original)
    return totals, wall


def alone(work: U._Update, repeats: int = 64) -> tuple[float, float]:
    """Wall us of the actor's and the critic's pass of one minibatch, each alone in this thread."""
    (features, basis), cfg, batch = work.encoded, work.config, work.batch
    mb = slice(0, cfg.minibatch_size)
    t = time.perf_counter()
    for _ in range(repeats):
        U._actor_pass(work.agent, cfg, batch, features, basis, mb, work.ent_coef, work.stats)
    actor = (time.perf_counter() - t) / repeats
    t = time.perf_counter()
    for _ in range(repeats):
        U._critic_pass(work.agent, cfg, features, batch.ret, mb)
    return actor * 1e6, (time.perf_counter() - t) / repeats * 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--updates", type=int, default=3)
    args = ap.parse_args()
    agent, opt, cfg, batch, flat = setup()
    with torch.no_grad():
        encoded = agent.encode(batch.obs)
    work = U._Update(agent, opt, cfg, batch, encoded, [], 0.01, flat, U.UpdateStats())
    timed_updates(work, 1)  # warm-up
    totals, wall = timed_updates(work, args.updates)
    minibatches = cfg.update_epochs * cfg.num_minibatches
    print(f"update wall {wall * 1e3:.0f} ms, {minibatches} minibatches")
    print("| piece (trainer's thread) | us per minibatch |\n|---|---:|")
    for name in PIECES:
        print(f"| {name} | {totals[name] / (args.updates * minibatches) * 1e6:.0f} |")
    actor, critic = alone(work)
    print(f"\nalone, one thread: actor pass {actor:.0f} us, critic pass {critic:.0f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
