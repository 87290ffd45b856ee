"""Where the trainer's thread spends a quick-preset update when the critic's pass of each minibatch runs in
the worker thread (the per-minibatch layout ``learn/update.py`` keeps for an unfused Adam), and each pass
alone.

The loop is ``update._in_step``'s with timers around its pieces (the same calls): the epoch's gather, the
critic's submit, the actor's pass, the wait for the critic's pass, the clip and the Adam step (the quick
preset's fused Adam through ``optimizer.step()``). On ``update_profile.setup``'s synthetic 32,768-row
rollout, 1 torch thread; the first update is a warm-up, then ``--updates`` are timed.

  python experiments/speed/update_pieces.py [--updates 3]

Prints microseconds per minibatch of each piece, and of each network's pass alone (no other thread).
"""

from __future__ import annotations

import argparse
import time

import torch
from update_profile import setup

from shepherd_core.learn import update as U


def timed_update(agent, opt, cfg, batch, flat, totals: dict[str, float]) -> None:
    """One update in the per-minibatch layout, its pieces' wall times added into ``totals``."""
    stats = U.UpdateStats()
    with torch.no_grad():
        features, basis = agent.encode(batch.obs)
    pool = U._critic_thread()
    for _ in range(cfg.update_epochs):
        t = time.perf_counter()
        perm = torch.randperm(cfg.batch_size)
        rows, feats, frame = batch.take(perm), features[perm], basis[perm]
        totals["gather"] += time.perf_counter() - t
        for start in range(0, cfg.batch_size, cfg.minibatch_size):
            mb = slice(start, start + cfg.minibatch_size)
            marks = [time.perf_counter()]
            flat.zero_grad()
            critic = pool.submit(U._critic_pass, agent, cfg, feats, rows.ret, mb)
            marks.append(time.perf_counter())
            U._actor_pass(agent, cfg, rows, feats, frame, mb, 0.01, stats)
            marks.append(time.perf_counter())
            critic.result()
            marks.append(time.perf_counter())
            flat.clip(cfg.max_grad_norm)
            marks.append(time.perf_counter())
            opt.step()
            marks.append(time.perf_counter())
            for name, a, b in zip(("zero + submit", "actor pass", "wait", "clip", "Adam step"), marks, marks[1:]):
                totals[name] += b - a


def alone(agent, cfg, batch, repeats: int = 64) -> tuple[float, float]:
    """Wall us of the actor's and the critic's pass of one minibatch, each alone in this thread."""
    with torch.no_grad():
        features, basis = agent.encode(batch.obs)
    mb, stats = slice(0, cfg.minibatch_size), U.UpdateStats()
    t = time.perf_counter()
    for _ in range(repeats):
        U._actor_pass(agent, cfg, batch, features, basis, mb, 0.01, stats)
    actor = (time.perf_counter() - t) / repeats
    t = time.perf_counter()
    for _ in range(repeats):
        U._critic_pass(agent, cfg, features, batch.ret, mb)
    return actor * 1e6, (time.perf_counter() - t) / repeats * 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--updates", type=int, default=3)
    args = ap.parse_args()
    agent, opt, cfg, batch, flat = setup()
    names = ("gather", "zero + submit", "actor pass", "wait", "clip", "Adam step")
    totals = dict.fromkeys(names, 0.0)
    timed_update(agent, opt, cfg, batch, flat, totals)
    totals = dict.fromkeys(names, 0.0)
    t = time.perf_counter()
    for _ in range(args.updates):
        timed_update(agent, opt, cfg, batch, flat, totals)
    wall = (time.perf_counter() - t) / args.updates
    steps = args.updates * cfg.update_epochs * cfg.num_minibatches
    print(f"update wall {wall * 1e3:.0f} ms, {cfg.update_epochs * cfg.num_minibatches} minibatches")
    print("| piece (trainer's thread) | us per minibatch |\n|---|---:|")
    for name in names:
        print(f"| {name} | {totals[name] / steps * 1e6:.0f} |")
    actor, critic = alone(agent, cfg, batch)
    print(f"\nalone, one thread: actor pass {actor:.0f} us, critic pass {critic:.0f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
