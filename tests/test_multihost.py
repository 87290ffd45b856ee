"""The ROS stack across "hosts": world + recorder in one network namespace, herders in two others.

Three namespaces (``world``: world node and recorder, ``a``: herders 0 and 1, ``b``: herder 2) on a
private 10.213.0.0/24 behind a bridge in a fourth (tests/netns_helpers.py); every process runs in
its namespace with ``ip netns exec``, so DDS traffic between hosts can only cross the veths.
- ``multicast``: default DDS discovery, ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET (SPDP multicast on
  the LAN), as on real machines of one LAN.
- ``discovery_server``: ``scripts/discovery_server`` in the world's namespace, every node with
  ROS_DISCOVERY_SERVER=10.213.0.1:11811, on a LAN whose bridge forwards no multicast: the episode
  can only run if discovery goes through the server.
The reference, ``single_host``: the same processes on this host with the project's localhost
discovery. Each run is a 3H-10T, C=1, seed-3 lockstep episode with the vortex controller and a
300-step limit; every recorded state (herders and targets, all 301 steps) equals the in-process
core bit for bit (BatchSim + single_herder_command with the packaged idle rule, the batch
evaluator's computation), and the world's metrics record equals the core's summary exactly.
Both hosts' veths carried the traffic.
Control for the server case: on the same multicast-free LAN without a server, a node in the
world's namespace discovers none of the herders' publishers within 15 s.

All runs equal the core exactly, hence each other. Needs root for the namespaces: those tests
are skipped elsewhere, with the reason; the single-host one runs everywhere.
"""

from __future__ import annotations

import json
import subprocess
import time

import numpy as np
import pytest

from netns_helpers import Lan, netns_unavailable_reason
from ros_nodes_helpers import log_text, stop

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SEED, N, M, C, STEPS = 3, 3, 10, 1, 300
HOST_OF = {0: "a", 1: "a", 2: "b"}  # herder id -> namespace
SERVER_PORT = 11811


@pytest.fixture(scope="module")
def core_episode():
    """The episode in-process, each herder's command as its node computes it (packaged idle rule,
    every herder active, t = k dt): herders (K+1, N, 2), targets (K+1, M, 2), summary."""
    from shepherd_core.controllers.vortex import VortexController
    from shepherd_core.params import load_herding, load_params
    from shepherd_core.selection import single_herder_command
    from shepherd_core.sim import BatchSim

    params, herding = load_params(), load_herding()
    controller = VortexController(params)
    sim = BatchSim.sample(params, N, M, C, [SEED], max_steps=STEPS)
    herders, targets = [sim.herders[0].copy()], [sim.targets[0].copy()]
    active = np.ones((1, N), dtype=bool)
    for k in range(STEPS):
        u = np.stack(
            [
                single_herder_command(
                    j,
                    controller,
                    sim.herders,
                    sim.targets,
                    sim.obstacles,
                    params,
                    active=active,
                    herding=herding,
                    t=k * params.dt,
                )
                for j in range(N)
            ]
        )
        sim.step(u[None])
        herders.append(sim.herders[0].copy())
        targets.append(sim.targets[0].copy())
    return np.stack(herders), np.stack(targets), sim.summaries()[0]


@pytest.fixture
def lan_factory():
    reason = netns_unavailable_reason()
    if reason:
        print(f"test_multihost: skipped: {reason}")
        pytest.skip(f"network namespaces unavailable: {reason}")
    made: list[Lan] = []

    def make(multicast: bool) -> Lan:
        made.append(Lan(["world", "a", "b"], multicast=multicast))
        return made[-1]

    yield make
    for lan in made:
        lan.close()


def lan_env(ros_env: dict) -> dict:
    """``ros_env`` for hosts on a LAN: SUBNET discovery range, without the localhost-only profile
    that scripts/env.sh installs for one-host runs (it whitelists 127.0.0.1)."""
    env = {**ros_env, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    return env


def popen_in(lan: Lan | None, host: str, cmd: list[str], env: dict, log) -> subprocess.Popen:
    """``cmd`` in ``host``'s namespace of ``lan`` (``lan`` None: in this namespace), output to ``log``."""
    with open(log, "wb") as f:
        return subprocess.Popen(
            lan.exec(host, cmd) if lan else cmd,
            env=env,
            stdout=f,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )


def run_episode(tmp_path, lan: Lan | None, env: dict) -> tuple[float, dict]:
    """Recorder and world on host ``world``, herders on ``HOST_OF``; wall s to the world's exit, metrics record.
    Asserts both exit 0."""
    metrics, bag = tmp_path / "metrics.jsonl", tmp_path / "bag"
    world_params = {
        "num_herders": N,
        "num_targets": M,
        "num_obstacles": C,
        "seed": SEED,
        "max_steps": STEPS,
        "episodes": 1,
        "startup_timeout_s": 120.0,
        "herder_timeout_s": 30.0,
        "extra_state_subscribers": 1,
        "metrics_path": metrics,
    }
    procs: list[subprocess.Popen] = []
    t0 = time.monotonic()
    try:
        recorder = popen_in(
            lan,
            "world",
            [
                "ros2",
                "run",
                "shepherd_bag",
                "recorder",
                "--ros-args",
                "-p",
                f"output_dir:={bag}",
                "-p",
                f"num_herders:={N}",
                "-p",
                "episodes:=1",
            ],
            env,
            tmp_path / "recorder.log",
        )
        procs.append(recorder)
        for i, host in HOST_OF.items():
            procs.append(
                popen_in(
                    lan,
                    host,
                    ["ros2", "run", "shepherd_herder", "herder", "--id", str(i), "--controller", "vortex"],
                    env,
                    tmp_path / f"herder_{i}.log",
                )
            )
        world_args = [a for k, v in world_params.items() for a in ("-p", f"{k}:={v}")]
        world = popen_in(
            lan,
            "world",
            ["ros2", "run", "shepherd_sim", "world", "--ros-args", *world_args],
            env,
            tmp_path / "world.log",
        )
        procs.append(world)
        try:
            world_rc = world.wait(170)
        except subprocess.TimeoutExpired:
            world_rc = None
        wall = time.monotonic() - t0
        assert world_rc == 0, f"world exit {world_rc}:\n{log_text(tmp_path / 'world.log')[-3000:]}\n" + "\n".join(
            f"herder_{i}: {log_text(tmp_path / f'herder_{i}.log')[-500:]}" for i in HOST_OF
        )
        assert recorder.wait(60) == 0, log_text(tmp_path / "recorder.log")[-3000:]
    finally:
        stop(procs)
    [logged] = [json.loads(line) for line in metrics.read_text().splitlines()]
    return wall, logged


def assert_equals_core(tmp_path, logged: dict, core_episode) -> None:
    """The recorded episode and the world's metrics equal the in-process core exactly."""
    from shepherd_bag.analyze import load_episodes

    [rec] = load_episodes(tmp_path / "bag")
    assert rec.steps.tolist() == list(range(STEPS + 1)) and rec.duplicates == 0
    h_core, t_core, summary = core_episode
    np.testing.assert_array_equal(rec.herders, h_core)  # bit for bit: exact float64 equality
    np.testing.assert_array_equal(rec.targets, t_core)
    assert np.abs(np.diff(rec.herders, axis=0)).max() > 0.01  # the herders did move
    assert logged["seed"] == SEED and logged["steps"] == summary.steps == STEPS
    assert logged["final_chi"] == summary.final_chi and logged["mean_path_length"] == summary.mean_path_length
    assert logged["gathering_step"] == summary.gathering_step
    assert logged["inactive_events"] == 0 and logged["rejected_commands"] == [0] * N


def test_single_host_episode_equals_the_core(tmp_path, ros_env, core_episode):
    """The reference: every process on this host (localhost discovery, the project's default)."""
    wall, logged = run_episode(tmp_path, None, ros_env)
    assert_equals_core(tmp_path, logged, core_episode)
    print(
        f"test_multihost[single_host]: world exit 0 after {wall:.1f} s, {logged.get('steps_per_s') or 0:.0f} steps/s, "
        f"final chi {logged['final_chi']!r}, mean path {logged['mean_path_length']!r}"
    )


@pytest.mark.parametrize("discovery", ["multicast", "discovery_server"])
def test_episode_across_namespaces_equals_the_core(tmp_path, ros_env, core_episode, lan_factory, discovery):
    from shepherd_core.paths import repo_root

    lan = lan_factory(multicast=discovery == "multicast")
    env = lan_env(ros_env)
    server = None
    if discovery == "discovery_server":
        env["ROS_DISCOVERY_SERVER"] = f"{lan.addr['world']}:{SERVER_PORT}"
        cmd = [
            str(repo_root() / "scripts" / "discovery_server"),
            "-i",
            "0",
            "-l",
            lan.addr["world"],
            "-p",
            str(SERVER_PORT),
        ]
        server = popen_in(lan, "world", cmd, env, tmp_path / "server.log")
    before = {h: lan.counters(h) for h in ("a", "b")}
    try:
        wall, logged = run_episode(tmp_path, lan, env)
    finally:
        stop([server] if server else [])
    after = {h: lan.counters(h) for h in ("a", "b")}
    assert_equals_core(tmp_path, logged, core_episode)
    # Every state reached each herder host over its veth, every command left it: >= 100 B per step.
    traffic = {h: {k: after[h][k] - before[h][k] for k in after[h]} for h in after}
    for h, d in traffic.items():
        assert d["rx_bytes"] > 100 * STEPS and d["tx_bytes"] > 100 * STEPS, (h, d)
    print(
        f"test_multihost[{discovery}]: world exit 0 after {wall:.1f} s (start to end, discovery included), "
        f"{logged.get('steps_per_s') or 0:.0f} steps/s, final chi {logged['final_chi']!r}, mean path "
        f"{logged['mean_path_length']!r}; "
        f"traffic {json.dumps(traffic)}"
    )


PROBE = """
import sys, time, rclpy
rclpy.init()
node = rclpy.create_node("probe")
topics, end = sys.argv[1:], time.monotonic() + 15.0
while time.monotonic() < end and not all(node.count_publishers(t) for t in topics):
    rclpy.spin_once(node, timeout_sec=0.1)
print("found", sum(node.count_publishers(t) > 0 for t in topics), flush=True)
"""


def test_without_a_server_a_multicast_free_lan_discovers_nothing(tmp_path, ros_env, lan_factory, python_exe):
    from shepherd_sim import topics

    lan = lan_factory(multicast=False)
    env = lan_env(ros_env)
    herders = [
        popen_in(
            lan,
            host,
            ["ros2", "run", "shepherd_herder", "herder", "--id", str(i), "--controller", "vortex"],
            env,
            tmp_path / f"herder_{i}.log",
        )
        for i, host in HOST_OF.items()
    ]
    try:
        end = time.monotonic() + 60
        started = lambda: all(f"herder {i} in /herder_{i}" in log_text(tmp_path / f"herder_{i}.log") for i in HOST_OF)  # noqa: E731
        while time.monotonic() < end and not started():
            time.sleep(0.2)  # each logs its start line once its publisher exists
        assert started(), {i: log_text(tmp_path / f"herder_{i}.log")[-500:] for i in HOST_OF}
        probe = subprocess.run(
            lan.exec("world", [python_exe, "-c", PROBE, *(topics.herder_cmd_topic(i) for i in HOST_OF)]),
            env=env,
            capture_output=True,
            text=True,
            timeout=90,
        )
    finally:
        stop(herders)
    assert probe.returncode == 0, probe.stderr[-2000:]
    assert probe.stdout.split() == ["found", "0"], probe.stdout
