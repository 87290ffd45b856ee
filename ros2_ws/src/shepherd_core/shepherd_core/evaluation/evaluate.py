"""Batch evaluator of the driving controllers on multi-agent episodes (ROS-free).

``python -m shepherd_core.evaluation.evaluate --herders 10 --targets 100 --obstacles 3 --episodes 1000
--seed 0 --controller both`` runs episodes seeded S..S+E-1 (identical episodes for every
controller) in a :class:`~shepherd_core.sim.BatchSim` of B slots per worker (``--chunk``; a slot
whose episode ends takes the worker's next seed, :class:`~shepherd_core.feed.Feed`), through
:func:`shepherd_core.rollout.run_batch`: the herder node's target selection and observation
code, one controller call per step for every herder of every unfinished episode.
Writes ``OUT/results.json`` (per-episode records and run metadata) and ``OUT/summary.md``.

Episodes end at chi >= chi* or after ``--max-steps`` (default ``episode_steps_multi`` =
30000 steps = 300 s at dt = 0.01). Closest-obstacle ties are broken by first index (no
shared generator), so every episode depends on its own seed only: the records do not depend
on ``--workers`` or ``--chunk``. By default one process per core (this one and ``--workers`` - 1
forked or spawned ones, see _start_method) takes its seeds from one queue (faster than numba threads on 2 cores:
bench/core_steps.py, results/core_benchmark.md).
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable


from shepherd_core.guard import guard_name
from shepherd_core.hold import hold_steps_of
from shepherd_core.machine import machine_info
from shepherd_core import registry
from shepherd_core.params import (
    HerdingConfig,
    Params,
    ParamsError,
    TrackingConfig,
    load_herding,
    load_params,
    load_tracking,
)
from shepherd_core.feed import Feed, Source
from shepherd_core.rollout import HerderLoss, run_batch
from shepherd_core.scenario import ScenarioError, check_scenario_args
from shepherd_core.selection import Controller
from shepherd_core.sim import BatchSim
from shepherd_core.time_scale import lab_time
from shepherd_core.unicycle import command_limit

from shepherd_core.controllers.policy import PolicyError
from shepherd_core.evaluation import record_files
from shepherd_core.paths import RUNS_DIR
from shepherd_core.evaluation.eval_args import (
    DEFAULT_MODEL,
    DEFAULT_WORKERS,
    add_common_args,
    add_guard_args,
    add_lab_args,
    add_unicycle_args,
    lab_overrides,
    controllers_of,
    parse_radius,
    tracking_overrides,
)
from shepherd_core.evaluation.report import format_stat, summarize, write_report

LEGACY_NAMES = {"ppo": "policy"}  # results files written before the rename say "ppo"
SEED_WAIT_S = 60.0  # s a worker waits for the shared seed queue before it gives up (a dead parent)


@dataclass(frozen=True)
class EvalConfig:
    """One evaluation: E episodes of N herders, M targets, C obstacles, seeds S..S+E-1."""

    herders: int
    targets: int
    obstacles: int
    episodes: int
    seed: int = 0
    controllers: tuple[str, ...] = field(default_factory=registry.controller_names)  # every registered controller
    model: str = str(DEFAULT_MODEL)
    max_steps: int | None = None  # None: params.episode_steps_multi
    sensing_radius: float | None = None  # xi in a.u.; None: unlimited
    chunk: int = 128  # slots of each worker's batch (a step costs about the same for few or many)
    workers: int = DEFAULT_WORKERS
    idle_behavior: str | None = None  # None: herding.yaml's (search); "goal_rim": the paper's rule
    herding_file: str | None = None  # the idle rules' settings file; None: the packaged herding.yaml
    kill: int = 0  # herders lost per episode (HerderLoss), drawn from the episode's seed
    kill_at: float = 10.0  # s
    revive_at: float | None = None  # s; None: lost for good
    herder_model: str | None = None  # None: shepherd.yaml's (holonomic); "unicycle"
    omega_max: float | None = None  # rad/s; None: shepherd.yaml's (2.84)
    unicycle_speed: float | None = None  # v_max, a.u./s; None: shepherd.yaml's (0: v_H)
    lab: tuple[tuple[str, Any], ...] = ()  # shepherd.yaml's lab keys set on the command line (eval_args.LAB_FLAGS)
    tracking: tuple[tuple[str, Any], ...] = ()  # unicycle.yaml keys overridden, (key, value) pairs
    hold_s: float = 0.0  # s of simulated time each episode runs past t_g (shepherd_core.hold); 0: ends at t_g
    collision_guard: str | None = None  # None: herding.yaml's (auto: barrier with bodies, else none)

    @property
    def seeds(self) -> list[int]:
        return list(range(self.seed, self.seed + self.episodes))

    @property
    def herding(self) -> HerdingConfig:
        """herding.yaml (or ``herding_file``) with ``idle_behavior`` and ``collision_guard`` overridden where set."""
        overrides = {} if self.idle_behavior is None else {"idle_behavior": self.idle_behavior}
        if self.collision_guard is not None:
            overrides["collision_guard"] = self.collision_guard
        return load_herding(self.herding_file, **overrides)

    @property
    def tracking_config(self) -> TrackingConfig:
        """unicycle.yaml with the ``tracking`` overrides (used where herders are unicycles)."""
        return load_tracking(**dict(self.tracking))

    def command_limit(self, params: Params) -> str:
        """How the driving controller limits its command under ``params``: box, or the tracking's for unicycles."""
        return command_limit(params, self.tracking_config if params.unicycle else None)

    def physics(self, params: Params) -> Params:
        """``params`` with ``herder_model``, ``omega_max``, ``unicycle_speed`` and the ``lab`` keys overridden
        where set."""
        keys = ("herder_model", "omega_max", "unicycle_speed")
        changes = {**{k: getattr(self, k) for k in keys if getattr(self, k) is not None}, **dict(self.lab)}
        return params.replace(**changes) if changes else params

    @property
    def loss(self) -> HerderLoss | None:
        return HerderLoss(self.kill, self.kill_at, self.revive_at) if self.kill else None

    def check(self, params: Params) -> None:
        """Raise ScenarioError (N, M, C, seed, episodes) or ValueError (the rest) with a one-line message."""
        check_scenario_args(self.herders, self.targets, self.obstacles, params, self.seed, self.episodes)
        for name in ("chunk", "workers"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name} must be >= 1, got {getattr(self, name)}")
        if not (math.isfinite(self.hold_s) and self.hold_s >= 0):
            raise ValueError(f"--hold-s must be a finite number of seconds >= 0, got {self.hold_s}")
        if self.max_steps is not None and self.max_steps < 1:
            raise ValueError(f"--max-steps must be >= 1, got {self.max_steps}")
        if self.sensing_radius is not None and not self.sensing_radius > 0:
            raise ValueError(f"--sensing-radius must be > 0 (or inf), got {self.sensing_radius}")
        if not 0 <= self.kill <= self.herders:
            raise ValueError(f"--kill must be in 0..{self.herders} (the herders), got {self.kill}")
        if self.revive_at is not None and not self.revive_at > self.kill_at:
            raise ValueError(f"--revive-at must be after --kill-at ({self.kill_at} s), got {self.revive_at}")
        if self.idle_behavior is not None and self.idle_behavior not in registry.IDLE_RULES:
            raise ValueError(
                f"unknown idle behavior {self.idle_behavior!r}: choose from {', '.join(registry.IDLE_RULES)}"
            )
        if self.collision_guard is not None:
            registry.resolve_guard(self.collision_guard, params)
        bad = [c for c in self.controllers if c not in registry.CONTROLLERS]
        if bad or not self.controllers:
            raise ValueError(f"unknown controller {bad}: choose from {registry.controller_names()}")


def read_results(path: Path) -> dict[str, Any]:
    """A results file of the evaluation tools (``results.json``, ``episodes.json``, plain or ``.gz``:
    :func:`record_files.read_json`), controller names as they are now (:func:`normalize_names`)."""
    return normalize_names(record_files.read_json(path))


def normalize_names(report: dict[str, Any]) -> dict[str, Any]:
    """``report`` with its controller names as they are now: "ppo" reads as "policy"."""
    if "controllers" in report:
        report["controllers"] = {LEGACY_NAMES.get(k, k): v for k, v in report["controllers"].items()}
    setup = report.get("setup", {})
    if "controllers" in setup:
        setup["controllers"] = [LEGACY_NAMES.get(k, k) for k in setup["controllers"]]
    return report


def sample_batch(params: Params, cfg: EvalConfig, seeds: list[int]) -> tuple[BatchSim | None, list[dict[str, Any]]]:
    """BatchSim of the feasible seeds, and the infeasible ones as {seed, error} records.

    A seed is infeasible when its obstacle layout cannot be sampled (ScenarioError).
    """
    hold = hold_steps_of(cfg.hold_s, params.dt)
    try:
        return BatchSim.sample(params, cfg.herders, cfg.targets, cfg.obstacles, seeds, cfg.max_steps, hold), []
    except ScenarioError:
        pass
    feasible, infeasible = [], []
    for s in seeds:
        try:
            BatchSim.sample(params, cfg.herders, cfg.targets, cfg.obstacles, [s], cfg.max_steps)
            feasible.append(s)
        except ScenarioError as exc:
            infeasible.append({"seed": s, "error": str(exc)})
    sim = (
        BatchSim.sample(params, cfg.herders, cfg.targets, cfg.obstacles, feasible, cfg.max_steps, hold)
        if feasible
        else None
    )
    return sim, infeasible


def episode_record(summary: Any, time_scale: float | None = None) -> dict[str, Any]:
    """JSON-ready record of one EpisodeSummary (NaN -> null), with t_g also in steps and, given the time
    scale k (``time_scale``, the evaluator's records), in lab seconds: ``t_g_lab_s`` = k t_g
    (:mod:`shepherd_core.time_scale`). The other times (gathering_time, hold_s) are the policy's seconds."""
    rec = summary.as_dict()
    rec["t_g_steps"] = rec["gathering_step"] if rec["success"] else None
    if time_scale is not None:
        rec["t_g_lab_s"] = lab_time(rec["gathering_time"], time_scale) if rec["success"] else None
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in rec.items()}


def run_chunk(
    params: Params,
    cfg: EvalConfig,
    seeds: list[int] | Source,
    controller: Controller,
    report: Callable[[int, float], None] | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Run the episodes of ``seeds`` (a list, or a :data:`~shepherd_core.feed.Source` the workers
    share) in one batch of ``cfg.chunk`` slots, each slot taking the next seed when its episode
    ends (:class:`~shepherd_core.feed.Feed`); returns (episode records, infeasible seeds), each in
    seed order.

    ``report(newly_finished, mean_chi_of_batch)`` is called whenever episodes end.
    """
    infeasible: list[dict[str, Any]] = []

    def sample(batch_seeds: list[int]) -> BatchSim | None:
        sim, bad = sample_batch(params, cfg, batch_seeds)
        infeasible.extend(bad)
        return sim

    feed = Feed(seeds, sample, report)
    sim = feed.first(cfg.chunk)
    if sim is None:
        return [], infeasible
    tracking = cfg.tracking_config if params.unicycle else None
    summaries = run_batch(sim, controller, None, cfg.sensing_radius, None, cfg.herding, cfg.loss, tracking, feed)
    records = sorted((episode_record(s, params.time_scale) for s in summaries), key=lambda r: r["seed"])
    return records, sorted(infeasible, key=lambda r: r["seed"])


# --- worker processes (``--workers`` > 1): each loads its own controller -------------------

_WORKER: dict[str, Any] = {}


def one_torch_thread() -> None:
    """torch, where a controller imported it (a policy file read for the first time), on one intra-op thread:
    the parallelism comes from ``--workers``. The loop itself runs no torch."""
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def _start_method() -> str:
    """How the workers start: forked (10 ms; the modules and kernels loaded here) on Linux while torch is
    not imported (the policy's packed weights came from their cache, controllers/policy_cache.py), else
    spawned (about 1 s of imports and kernel loads each): a fork after torch has started its thread
    pool can hang the child."""
    return "fork" if sys.platform == "linux" and "torch" not in sys.modules else "spawn"


def _worker_init(params: Params, name: str, model: str, queue: Any, limit: str = "box", seeds: Any = None) -> None:
    controller = registry.make_controller(name, params, model, limit)[0]
    one_torch_thread()
    _WORKER.update(params=params, controller=controller, queue=queue, seeds=seeds)


def _queue_source(seeds: Any) -> Source:
    """Seeds from the queue the workers share, until this worker takes its end marker (None)."""
    ended = False

    def take(n: int) -> list[int]:
        nonlocal ended
        out: list[int] = []
        while not ended and len(out) < n:
            seed = seeds.get(timeout=SEED_WAIT_S)
            if seed is None:
                ended = True
            else:
                out.append(seed)
        return out

    return take


def _worker_chunk(cfg: EvalConfig, seeds: list[int] | None) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The worker's share: ``seeds``, or (None) seeds from the shared queue until its end marker."""
    queue = _WORKER["queue"]
    source = seeds if seeds is not None else _queue_source(_WORKER["seeds"])
    return run_chunk(_WORKER["params"], cfg, source, _WORKER["controller"], lambda n, chi: queue.put((n, chi)))


def warn_tracking_mismatch(model_info: dict[str, Any] | None, tracking: TrackingConfig) -> None:
    """One line on stderr where the model's sidecar records a training law other than ``tracking``
    (the run is still made: comparing laws is what the flags are for)."""
    trained = (model_info or {}).get("sidecar", {}).get("tracking")
    if not trained:
        return
    used = tracking.as_dict()
    diff = {k: v for k, v in trained.items() if used.get(k) != v}
    if diff:
        print(
            f"warning: {model_info['path']} was trained with tracking "
            + ", ".join(f"{k} {v}" for k, v in diff.items())
            + "; this run drives with "
            + ", ".join(f"{k} {used.get(k)}" for k in diff),
            file=sys.stderr,
        )


def evaluate_controller(params: Params, cfg: EvalConfig, name: str, progress: bool = True) -> dict[str, Any]:
    """All episodes of ``cfg`` under controller ``name``: records, infeasible seeds, summary, wall time."""
    from tqdm import tqdm

    limit = cfg.command_limit(params)
    controller, model_info = registry.make_controller(name, params, cfg.model, limit)
    one_torch_thread()
    if params.unicycle:
        warn_tracking_mismatch(model_info, cfg.tracking_config)
    seeds = cfg.seeds
    # Every worker takes its next seeds from one queue, so the workers end together; fewer slots
    # where a worker would get fewer seeds (the records depend on neither).
    workers = min(cfg.workers, len(seeds))
    cfg = EvalConfig(**{**asdict(cfg), "chunk": min(cfg.chunk, -(-len(seeds) // workers))})
    bar = tqdm(
        total=len(seeds),
        desc=f"{name} {cfg.herders}H-{cfg.targets}T C={cfg.obstacles}",
        unit="ep",
        disable=not progress,
        dynamic_ncols=True,
    )

    def report(n: int, chi: float) -> None:
        bar.set_postfix(chi=f"{chi:.2f}")
        bar.update(n)

    start = time.perf_counter()
    results = []
    if workers == 1:
        results = [run_chunk(params, cfg, seeds, controller, report)]
    else:
        results = _run_parallel(params, cfg, name, limit, seeds, workers, controller, report)
    wall = time.perf_counter() - start
    bar.close()
    records = sorted((r for rec, _ in results for r in rec), key=lambda r: r["seed"])
    infeasible = sorted((r for _, inf in results for r in inf), key=lambda r: r["seed"])
    return {
        "wall_s": wall,
        "model": model_info,
        "summary": summarize(records, len(infeasible), params),
        "infeasible": infeasible,
        "episodes": records,
    }


def _run_parallel(
    params: Params,
    cfg: EvalConfig,
    name: str,
    limit: str,
    seeds: list[int],
    workers: int,
    controller: Controller,
    report: Callable[[int, float], None],
) -> list:
    """``workers`` - 1 worker processes (:func:`_start_method`) and this one take their seeds from one queue: this
    process starts on its share at once (it has loaded everything), the workers as they come up."""
    import multiprocessing as mp
    import queue as queue_mod
    from concurrent.futures import ProcessPoolExecutor

    ctx = mp.get_context(_start_method())
    q, shared = ctx.Queue(), ctx.Queue()
    for seed in [*seeds, *[None] * workers]:  # then one end marker per taker
        shared.put(seed)

    def drain() -> None:
        while True:
            try:
                report(*q.get_nowait())
            except queue_mod.Empty:
                return

    def own_report(n: int, chi: float) -> None:
        report(n, chi)
        drain()

    with ProcessPoolExecutor(
        workers - 1, mp_context=ctx, initializer=_worker_init, initargs=(params, name, cfg.model, q, limit, shared)
    ) as pool:
        futures = [pool.submit(_worker_chunk, cfg, None) for _ in range(workers - 1)]
        results = [run_chunk(params, cfg, _queue_source(shared), controller, own_report)]
        while not all(f.done() for f in futures):
            try:
                report(*q.get(timeout=0.5))
            except queue_mod.Empty:
                pass
        results += [f.result() for f in futures]
    drain()
    return results


def run_evaluation(
    cfg: EvalConfig, params: Params | None = None, progress: bool = True, command: str | None = None
) -> dict[str, Any]:
    """Evaluate every controller of ``cfg`` on the same seeds; the full report as a JSON-ready dict."""
    params = cfg.physics(load_params() if params is None else params)
    cfg.check(params)
    setup = asdict(cfg)
    setup["herder_model"] = params.herder_model
    setup["tracking"] = cfg.tracking_config.as_dict() if params.unicycle else None
    setup["controllers"] = list(cfg.controllers)
    setup["max_steps"] = params.episode_steps_multi if cfg.max_steps is None else cfg.max_steps
    setup["seeds"] = [cfg.seed, cfg.seed + cfg.episodes - 1]
    setup["herding"] = cfg.herding.as_dict()
    setup["collision_guard"] = guard_name(params, cfg.herding)  # the guard that ran (auto resolved)
    report: dict[str, Any] = {
        "command": command,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": machine_info(),  # with the code's provenance
        "setup": setup,
        "params": params.as_dict(),
        "controllers": {},
    }
    cfg_run = EvalConfig(**{**asdict(cfg), "max_steps": setup["max_steps"]})
    for name in cfg.controllers:
        report["controllers"][name] = evaluate_controller(params, cfg_run, name, progress)
    return report


def default_out(cfg: EvalConfig) -> Path:
    xi = "" if cfg.sensing_radius is None else f"_xi{cfg.sensing_radius:g}"
    return RUNS_DIR / "multi" / f"{cfg.herders}h{cfg.targets}t_c{cfg.obstacles}_e{cfg.episodes}_s{cfg.seed}{xi}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/evaluate",
        description="Batch evaluation of the policy / vortex herders on multi-agent episodes (ROS-free core).",
    )
    parser.add_argument("--herders", type=int, required=True)
    parser.add_argument("--targets", type=int, required=True)
    parser.add_argument("--obstacles", type=int, required=True)
    parser.add_argument("--episodes", type=int, required=True)
    parser.add_argument(
        "--sensing-radius", type=parse_radius, default=None, help="xi in a.u. (default inf: herders see everything)"
    )
    parser.add_argument("--kill", type=int, default=0, help="herders lost per episode, drawn from its seed (default 0)")
    parser.add_argument("--kill-at", type=float, default=10.0, help="s of simulated time when they stop (default 10)")
    parser.add_argument("--revive-at", type=float, default=None, help="s when they come back (default: never)")
    parser.add_argument(
        "--hold-s",
        type=float,
        default=0.0,
        help="s of simulated time each episode runs past t_g, with the hold metrics (default 0: ends at t_g)",
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="output folder (default runs/multi/<N>h<M>t_c<C>_e<E>_s<S>)"
    )
    add_common_args(parser)
    add_unicycle_args(parser)
    add_lab_args(parser)
    add_guard_args(parser)
    args = parser.parse_args(argv)
    cfg = EvalConfig(
        herders=args.herders,
        targets=args.targets,
        obstacles=args.obstacles,
        episodes=args.episodes,
        seed=args.seed,
        controllers=controllers_of(args.controller),
        model=args.model,
        max_steps=args.max_steps,
        sensing_radius=args.sensing_radius,
        chunk=args.chunk,
        workers=args.workers,
        idle_behavior=args.idle_behavior,
        herding_file=args.herding_file,
        kill=args.kill,
        kill_at=args.kill_at,
        revive_at=args.revive_at,
        herder_model=args.herder_model,
        omega_max=args.omega_max,
        unicycle_speed=args.unicycle_speed,
        tracking=tracking_overrides(args),
        lab=tuple(lab_overrides(args).items()),
        hold_s=args.hold_s,
        collision_guard=args.collision_guard,
    )
    out = args.out if args.out is not None else default_out(cfg)
    command = "scripts/evaluate " + shlex.join(sys.argv[1:] if argv is None else argv)
    try:
        report = run_evaluation(cfg, progress=not args.no_progress, command=command)
    except (ValueError, ParamsError, PolicyError, ScenarioError) as exc:
        print(f"evaluate: error: {exc}", file=sys.stderr)
        return 2
    write_report(report, out)
    for name, res in report["controllers"].items():
        s = res["summary"]
        rate = "n/a" if s["success_rate"] is None else f"{100 * s['success_rate']:.1f}%"
        print(
            f"{name}: success {rate} of {s['episodes']}, t_g {format_stat(s['t_g_steps'], 1, 0)} "
            f"steps, wall {res['wall_s']:.1f} s"
        )
    print(f"wrote {out / 'results.json'} and {out / 'summary.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
