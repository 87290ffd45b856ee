"""The effective diffusion of free robot targets (``target_model: unicycle_robots``).

A robot target's driver holds a noise velocity over each noise period T_n (1 / target_command_rate
s of the policy's time, kernels.records.noise_period) and tracks it, at the command rate, with the
herders' point-offset law under v_max and omega_max: a coloured noise that the robot follows only
in part. This measures the diffusion coefficient it shows: free robots (one herder far out
of reach, no obstacles, no walls), their mean squared displacement MSD(t) = <|x(t) - x(0)|^2>
fitted by 4 D t + c over t >= ``fit_from`` s (policy time, >> T_c and the heading's memory); the
robots are split into ``groups`` groups fitted apart, D their mean and its standard error
std / sqrt(groups). ``target_noise_gain`` in shepherd.yaml is calibrated with it (a point,
``--points``, gives D by construction: a check of the method).

    python -m shepherd_core.studies.robot_diffusion --time-scale 1 11 --robots 4000 --duration 60 \\
        --points --out runs/robot_diffusion/robot_diffusion.json
    python -m shepherd_core.studies.robot_diffusion --time-scale 11 --calibrate  # the gain for k = 11

Measured (4000 robots, 60 s, fit over 10..60 s): the robot's D is k-dependent, through its turn
rate in the policy's time (k x omega_max) and its command period. At gain 1 it is 0.50 D at k = 1
(2.84 rad/s cannot follow a noise that turns every 0.1 s) and 0.66 D at k = 11 (the reversing
point-offset law loses part of the displacement where it flips between front and back):
target_noise_gain 1.44 (shepherd.yaml) gives D within 3% at k = 1, 1.23 at k = 11 (a Burger at
0.3 m/a.u.).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from shepherd_core.params import Params, load_params
from shepherd_core.scenario import Scenario
from shepherd_core.sim import BatchSim


@dataclass(frozen=True)
class DiffusionFit:
    """D (a.u.^2/s) of the MSD fit 4 D t + c, its standard error over the robot groups, the mean
    intercept c (a.u.^2), the fit window [fit_from, duration] s, robots, time scale, noise gain and
    command period (steps)."""

    diffusion: float
    stderr: float
    intercept: float
    fit_from: float
    duration: float
    robots: int
    time_scale: float
    noise_gain: float
    period: int
    target_model: str


def free_robot_sim(params: Params, num_robots: int, steps: int, seed: int) -> BatchSim:
    """One episode of ``num_robots`` targets spread on a 50 x 50 grid-free disc (positions from
    the episode's rng), one herder 1e6 a.u. away (out of reach), no obstacles."""
    rng = np.random.default_rng(seed)
    r = params.domain_radius * np.sqrt(rng.random(num_robots))
    a = rng.uniform(-np.pi, np.pi, num_robots)
    targets = np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
    scenario = Scenario(herders=np.full((1, 2), 1e6), targets=targets, obstacle_centers=np.zeros((0, 2)))
    return BatchSim(params.replace(chi_star=1.0), [scenario], [rng], [seed], steps)


def msd(params: Params, num_robots: int, duration: float, seed: int, every: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Displacements of free robots: times (S,) s and squared displacements (S, num_robots) a.u.^2,
    sampled every ``every`` steps over ``duration`` s of policy time."""
    steps = int(round(duration / params.dt))
    sim = free_robot_sim(params, num_robots, steps, seed)
    start = sim.targets[0].copy()
    zero = np.zeros((1, 1, 2))
    times, sq = [0.0], [np.zeros(num_robots)]
    for k in range(1, steps + 1):
        sim.step(zero)
        if k % every == 0:
            d = sim.targets[0] - start
            times.append(k * params.dt)
            sq.append((d * d).sum(axis=-1))
    return np.asarray(times), np.asarray(sq)


def measure_diffusion(
    params: Params,
    num_robots: int = 4000,
    duration: float = 60.0,
    fit_from: float = 10.0,
    seed: int = 0,
    groups: int = 20,
) -> DiffusionFit:
    """D of free robots (module doc): ``params`` as given (target_model, time_scale, gain)."""
    from shepherd_core.kernels.records import command_period

    t, sq = msd(params, num_robots, duration, seed)
    window = t >= fit_from
    design = np.stack([4.0 * t[window], np.ones(window.sum())], axis=-1)
    fits = []
    for part in np.array_split(np.arange(num_robots), groups):
        y = sq[window][:, part].mean(axis=-1)
        fits.append(np.linalg.lstsq(design, y, rcond=None)[0])
    fits = np.asarray(fits)
    return DiffusionFit(
        float(fits[:, 0].mean()),
        float(fits[:, 0].std(ddof=1) / np.sqrt(groups)),
        float(fits[:, 1].mean()),
        fit_from,
        duration,
        num_robots,
        float(params.time_scale),
        float(params.target_noise_gain),
        command_period(params),
        params.target_model,
    )


def calibrate(params: Params, iterations: int = 3, **measure: float) -> tuple[float, DiffusionFit]:
    """The target_noise_gain at which free robots diffuse at D under ``params`` (time_scale,
    command rate, tracking): g <- g sqrt(D / D_measured), ``iterations`` times from ``params``'
    gain (D is close to proportional to g^2 below the speed limits); returns (g, the last fit at g)."""
    gain = float(params.target_noise_gain)
    fit = measure_diffusion(params, **measure)
    for _ in range(iterations):
        gain = gain * float(np.sqrt(params.diffusion / fit.diffusion))
        fit = measure_diffusion(params.replace(target_noise_gain=gain), **measure)
    return gain, fit


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m shepherd_core.studies.robot_diffusion", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--time-scale", type=float, nargs="+", default=[1.0], help="time scales k to measure at")
    parser.add_argument("--robots", type=int, default=4000)
    parser.add_argument("--duration", type=float, default=60.0, help="s of policy time")
    parser.add_argument("--fit-from", type=float, default=10.0, help="s: start of the fit window")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--groups", type=int, default=20)
    parser.add_argument("--gain", type=float, default=None, help="target_noise_gain (default: shepherd.yaml's)")
    parser.add_argument("--points", action="store_true", help="also measure point targets (the method's check)")
    parser.add_argument("--calibrate", action="store_true", help="find the gain that gives D at each k (3 iterations)")
    parser.add_argument(
        "--out", type=Path, default=None, help="JSON: d_target, d_measured, d_stderr of the first k's robots, every fit"
    )
    args = parser.parse_args(argv)
    base = load_params(target_model="unicycle_robots")
    if args.gain is not None:
        base = base.replace(target_noise_gain=args.gain)
    fits = []
    for k in args.time_scale:
        models = ("unicycle_robots", "points") if args.points else ("unicycle_robots",)
        for model in models:
            params = base.replace(time_scale=k, target_model=model)
            measure = dict(
                num_robots=args.robots,
                duration=args.duration,
                fit_from=args.fit_from,
                seed=args.seed,
                groups=args.groups,
            )
            if args.calibrate and model != "points":
                fit = calibrate(params, **measure)[1]
            else:
                fit = measure_diffusion(params, **measure)
            fits.append(fit)
            print(
                f"{model:16s} k={k:g} gain={fit.noise_gain:.4f} period={fit.period} steps: D = {fit.diffusion:.5f} "
                f"+- {fit.stderr:.5f} a.u.^2/s (D/D0 = {fit.diffusion / base.diffusion:.4f}), c = {fit.intercept:.4f}"
            )
            sys.stdout.flush()
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        robot = next(f for f in fits if f.target_model == "unicycle_robots")
        summary = {
            "argv": sys.argv[1:] if argv is None else argv,
            "d_target": float(base.diffusion),
            "d_measured": robot.diffusion,  # the first robot fit's (the first --time-scale)
            "d_stderr": robot.stderr,
            "time_scale": robot.time_scale,
            "noise_gain": robot.noise_gain,
            "fits": [asdict(f) for f in fits],
        }
        args.out.write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
