"""results/unicycle: a quick screen of unicycle-herder options on a few seeds, one process.

Runs 10H-100T C=3 episodes with unicycle herders (omega_max 2.84 rad/s unless given, the tracking
of config/unicycle.yaml) in one batch (BatchSim + run_batch, the evaluator's closed loop) and
prints success and the mean t_g of the successes. ``--smooth-tau`` low-passes each herder's
holonomic command (u <- u + dt / (tau + dt) (u_new - u)) before the tracking law, an option
screened and not kept (so it lives here, not in the core); so is ``--turn-price``, a selection
that ranks each herder's admissible targets by their distance from the goal minus C a.u. per rad
the herder would have to turn toward them. ``--herding-set`` overrides herding.yaml keys (the idle rule).
Two more conversions screened and not kept: ``--ghost-steps K`` tracks the mean velocity of a
holonomic "ghost" team that the policy drives K steps ahead of the robots over frozen targets
(the policy's quick swings averaged without lag), and ``--obstacle-feedforward axle|point`` tracks
{u + F_o(X)}_{v_H}, the velocity the paper's holonomic herder would have at X (the physics gives
unicycles no F_o). For choosing options, not for results tables (those come from scripts/evaluate
through run.sh).

``--oracle-turn PHASE`` is a diagnostic, not a law: it breaks the robot's physics to show where the
turn rate costs time. The herders in PHASE (``push``: a target within ``--oracle-near`` a.u.;
``approach``: a target farther; ``idle``: none; ``all``) face their command's direction at once
(their yaw set before the step, then v = +-|u|, omega = 0), or with ``--oracle-boost K`` turn at
K omega_max while the others keep omega_max.

Usage: python experiments/unicycle/screen.py --seeds 0..19 [--controller vortex] [--model M.pt] [--omega-max 2.84]
           [--smooth-tau 0.05] [--turn-price 1.0] [--ghost-steps 3] [--obstacle-feedforward axle|point]
           [--oracle-turn push|approach|idle|all [--oracle-near 3] [--oracle-boost K]]
           [--holonomic] [--herding-set key=value ...] [key=value ...]
       key=value: config/unicycle.yaml keys, e.g. reverse_hysteresis=0.3 command_limit=box; with --holonomic
       only command_limit applies (its default there is the packaged disc: command_limit=box is the paper's)
"""

from __future__ import annotations

import argparse
import inspect
import time

import numpy as np
import yaml

from shepherd_core import registry, rollout, selection
from shepherd_core.dynamics import saturate
from shepherd_core.geometry import obstacle_force
from shepherd_core.params import load_herding, load_params, load_tracking
from shepherd_core.paths import default_model_path
from shepherd_core.sim import BatchSim
from shepherd_core.unicycle import command_limit, drive_commands, driving_points


def smoothed_drive(tau: float):
    """drive_commands with each herder's command (B, N, 2) low-passed over time constant tau (s)."""
    state: dict[str, np.ndarray] = {}

    def drive(commands, yaw, params, tracking, direction=None):
        prev = state.get("u")
        u = commands if prev is None else prev + params.dt / (tau + params.dt) * (commands - prev)
        state["u"] = u.copy()
        return drive_commands(u, yaw, params, tracking, direction)

    return drive


def turn_priced_selection(price: float) -> None:
    """Replace the selection of the closed loop with one that prices the turn: each herder takes the
    admissible target (eq. 10's mask) with the largest |T| - price * angle(d, T - H), d its driving
    direction (rad; the paper's rule is price 0). Patches rollout and selection for this process."""
    heading: dict[str, np.ndarray] = {}
    commands, observe = rollout.herder_commands, selection.observe

    signature = inspect.signature(commands)

    def herder_commands(*args, **kwargs):
        heading["d"] = signature.bind(*args, **kwargs).arguments.get("heading")
        return commands(*args, **kwargs)

    def priced_observe(herders, targets, obstacles, params, episodes=None, rng=None, sensing_radius=None, active=None):
        obs, has, idle = observe(herders, targets, obstacles, params, episodes, rng, sensing_radius, active)
        if heading["d"] is None:  # holonomic herders: no driving direction, the paper's selection
            return obs, has, idle
        mask = selection.admissible_targets(herders, targets, params, sensing_radius, active)  # (B, N, M)
        to_target = targets[:, None, :, :] - herders[:, :, None, :]  # (B, N, M, 2)
        cos = (to_target * heading["d"][:, :, None, :]).sum(-1) / np.maximum(np.linalg.norm(to_target, axis=-1), 1e-9)
        score = np.linalg.norm(targets, axis=-1)[:, None, :] - price * np.arccos(np.clip(cos, -1.0, 1.0))
        chosen = np.where(mask, score, -np.inf).argmax(-1)
        obs[..., 2:4] = np.where(has[..., None], np.take_along_axis(targets, chosen[..., None], axis=1), obs[..., 2:4])
        return obs, has, idle

    rollout.herder_commands, selection.observe = herder_commands, priced_observe


def ghost_commands(controller, views, targets, obstacles, params, t, extra, steps=1):
    """The holonomic commands (B, N, 2) a.u./s that closed_loop_commands hands the tracking law, given
    the herders' ``views`` (rollout.herder_views: seen, own, heading) and ``extra``, its last six
    arguments; or with ``steps`` > 1 the mean velocity of a ghost team that the same selection and
    controller drive ``steps`` steps ahead over the frozen targets."""
    rng, sensing_radius, active, episodes, herding, memory = extra
    seen, own, heading = views
    start = seen if own is None else own
    ghost_seen, ghost_own = seen, start
    for k in range(steps):
        u = selection.herder_commands(
            controller, ghost_seen, targets, obstacles, params, rng, sensing_radius, active, episodes, herding,
            t + k * params.dt, memory, None if own is None else ghost_own, heading,
        )  # fmt: skip
        if steps > 1:
            ghost_seen, ghost_own = ghost_seen + u * params.dt, ghost_own + u * params.dt
    return u if steps == 1 else (ghost_own - start) / (steps * params.dt)


def closed_loop_variant(ghost_steps: int = 1, feedforward: str = "") -> None:
    """Replace the evaluator's closed_loop_commands for this process: each unicycle tracks
    :func:`ghost_commands` over ``ghost_steps`` and, with ``feedforward`` (axle | point),
    {u + F_o(X)}_{v_H} with X its axle or its driving point."""

    def commands(controller, herders, yaw, targets, obstacles, params, t, direction, tracking, *extra):
        views = rollout.herder_views(herders, yaw, params, tracking, direction)
        u = ghost_commands(controller, views, targets, obstacles, params, t, extra, ghost_steps)
        if feedforward:
            x = herders if feedforward == "axle" else driving_points(herders, yaw, tracking, direction)
            u = saturate(u + obstacle_force(x, obstacles, params), params.herder_speed)
        return rollout.robot_commands(u, yaw, params, tracking, direction)

    rollout.closed_loop_commands = commands


ORACLE_PHASES = ("push", "approach", "idle", "all")


def oracle_turn(phase: str, near: float, boost: float, omega_max: float) -> None:
    """Replace the evaluator's closed_loop_commands for this process: the herders in ``phase``
    (:data:`ORACLE_PHASES`; its target within ``near`` a.u. of the axle is ``push``) turn at once
    (``boost`` 0: the live yaw array, which run_batch passes, set to the command's driving direction)
    or at ``boost`` x ``omega_max`` (the sim's limit is that; everyone else is clipped to ``omega_max``)."""

    def commands(controller, herders, yaw, targets, obstacles, params, t, direction, tracking, *extra):
        views = rollout.herder_views(herders, yaw, params, tracking, direction)
        u = ghost_commands(controller, views, targets, obstacles, params, t, extra)
        _, sensing_radius, active = extra[:3]  # rng, sensing_radius, active
        chosen, has = selection.select_targets(views[0], targets, params, sensing_radius, active)
        target = np.take_along_axis(targets, np.maximum(chosen, 0)[..., None], axis=1)
        close = np.linalg.norm(target - herders, axis=-1) < near
        mask = {"push": has & close, "approach": has & ~close, "idle": ~has, "all": np.ones_like(has)}[phase]
        cmd = rollout.robot_commands(u, yaw, params, tracking, direction)
        if boost > 0:
            cmd[..., 1] = np.where(mask, cmd[..., 1], np.clip(cmd[..., 1], -omega_max, omega_max))
            return cmd
        mask &= np.hypot(u[..., 0], u[..., 1]) > 0.0
        along = direction[mask, None] * u[mask]
        yaw[mask] = np.arctan2(along[:, 1], along[:, 0])
        cmd[mask, 0], cmd[mask, 1] = direction[mask] * np.hypot(along[:, 0], along[:, 1]), 0.0
        return cmd

    rollout.closed_loop_commands = commands


def parse_override(text: str) -> tuple[str, object]:
    """'key=value' -> (key, value as YAML reads it: true, 0.5, disc)."""
    key, _, value = text.partition("=")
    return key, yaml.safe_load(value)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", required=True, help="first..last or comma-separated")
    ap.add_argument("--model", default=str(default_model_path()))
    ap.add_argument("--controller", choices=registry.controller_names(), default="policy")
    ap.add_argument("--omega-max", type=float, default=2.84, help="rad/s")
    ap.add_argument("--smooth-tau", type=float, default=0.0, help="s; 0: the command as it is")
    ap.add_argument("--steps", type=int, default=30000)
    ap.add_argument(
        "--holonomic",
        action="store_true",
        help="holonomic herders instead (the policy limited as command_limit=box|disc says): the baseline",
    )
    ap.add_argument("--turn-price", type=float, default=0.0, help="a.u. per rad; 0: the paper's selection")
    ap.add_argument("--ghost-steps", type=int, default=1, help="track a ghost team's mean velocity over K steps")
    ap.add_argument("--obstacle-feedforward", choices=["axle", "point"], help="track {u + F_o(X)}_vH")
    ap.add_argument("--oracle-turn", choices=ORACLE_PHASES, help="diagnostic: herders in this phase turn at once")
    ap.add_argument("--oracle-near", type=float, default=3.0, help="a.u.: a target this close is the push phase")
    ap.add_argument("--oracle-boost", type=float, default=0.0, help="K > 0: turn at K omega_max instead of at once")
    ap.add_argument(
        "--herding-set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a herding.yaml key overridden (repeatable), e.g. idle_behavior=contain",
    )
    ap.add_argument("tracking", nargs="*", help="unicycle.yaml keys overridden, key=value (e.g. reverse=false)")
    args = ap.parse_args()
    if args.oracle_boost and not args.oracle_turn:
        ap.error("--oracle-boost needs --oracle-turn")
    if args.oracle_turn and (args.holonomic or args.ghost_steps > 1 or args.obstacle_feedforward):
        ap.error(
            "--oracle-turn is a diagnostic of the default conversion: not with --holonomic, --ghost-steps or "
            "--obstacle-feedforward"
        )
    first, _, last = args.seeds.partition("..")
    seeds = list(range(int(first), int(last) + 1)) if last else [int(s) for s in args.seeds.split(",")]
    params = load_params()
    if not args.holonomic:
        params = params.replace(herder_model="unicycle", omega_max=args.omega_max * max(args.oracle_boost, 1.0))
    if args.smooth_tau > 0:
        rollout.drive_commands = smoothed_drive(args.smooth_tau)
    if args.turn_price > 0:
        turn_priced_selection(args.turn_price)
    if args.ghost_steps > 1 or args.obstacle_feedforward:
        closed_loop_variant(args.ghost_steps, args.obstacle_feedforward or "")
    if args.oracle_turn:
        oracle_turn(args.oracle_turn, args.oracle_near, args.oracle_boost, args.omega_max)
    tracking = load_tracking(**dict(parse_override(kv) for kv in args.tracking))
    limit = tracking.command_limit if args.holonomic else command_limit(params, tracking)
    controller, _ = registry.make_controller(args.controller, params, args.model, limit)
    start = time.perf_counter()
    sim = BatchSim.sample(params, 10, 100, 3, seeds, args.steps)
    res = rollout.run_batch(
        sim, controller, herding=load_herding(**dict(parse_override(kv) for kv in args.herding_set)), tracking=tracking
    )
    t_g = [r.gathering_step for r in res if r.success]
    print(
        f"{args.controller} {args.model} {'holonomic' if args.holonomic else f'omega_max {args.omega_max:g}'} "
        f"smooth_tau {args.smooth_tau:g} turn_price {args.turn_price:g} ghost_steps {args.ghost_steps} "
        f"obstacle_feedforward {args.obstacle_feedforward} oracle_turn {args.oracle_turn} near {args.oracle_near:g} "
        f"boost {args.oracle_boost:g} {' '.join(args.herding_set + args.tracking)}: "
        f"{len(t_g)}/{len(res)} gathered, mean t_g {np.mean(t_g) if t_g else float('nan'):.0f} steps, "
        f"{time.perf_counter() - start:.0f} s"
    )


if __name__ == "__main__":
    main()
