"""Shared pytest fixtures for the shepherd test suite.

Run the suite with ``scripts/test`` (it runs scripts/setup and sources scripts/env.sh, which puts
the venv, the colcon install of ros2_ws and the ament index on the environment).

Markers: ``ros`` (needs the ROS 2 environment: DDS, the colcon install, ``ros2 run``) and ``slow``
(longer than a few seconds). The core's tests need no ROS: in a plain venv with only
``pip install -e ros2_ws/src/shepherd_core`` run ``pytest -m "not ros"``. Selecting a ``ros``
test without the ROS environment stops the run with one line saying how to set it up.

DDS isolation: every test that talks over DDS must use its own ROS_DOMAIN_ID. ``domain_id``
reserves a free one per test (ros-jazzy-domain-coordinator, ids 1..100), ``ros_env`` gives a copy
of os.environ for subprocesses with that id, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and
FASTDDS_BUILTIN_TRANSPORTS=UDPv4 (no shared-memory files in /dev/shm that a killed process could
leave behind). The pytest process itself also gets a session-wide reserved domain and the same
transport settings, for tests that use rclpy in-process.

Tests never read or write the committed results: opening a file under results/ or experiments/
in the test process fails (an audit hook on ``open``); fixtures live in tests/data/.
"""

import contextlib
import os
import re
import pathlib
import sys
import tempfile

import pytest

REPO_ROOT = pathlib.Path(__file__).resolve().parent.parent
OFF_LIMITS = tuple(str(REPO_ROOT / name) + os.sep for name in ("results", "experiments"))


def refuse_off_limits(event: str, args: tuple) -> None:
    """Audit hook: an ``open`` of a path under results/ or experiments/ raises PermissionError."""
    if event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
        path = os.path.abspath(os.fsdecode(args[0]))
        if path.startswith(OFF_LIMITS):
            raise PermissionError(f"tests never open results/ or experiments/ (copy a fixture to tests/data/): {path}")


sys.addaudithook(refuse_off_limits)

DDS_ENV = {
    "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
    "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
}

_session_domain = contextlib.ExitStack()
_session_cache = contextlib.ExitStack()


def ros_available() -> bool:
    """True inside the shepherd ROS environment (scripts/env.sh sourced, rclpy importable)."""
    if not os.environ.get("SHEPHERD_ENV"):
        return False
    try:
        import domain_coordinator  # noqa: F401
        import rclpy  # noqa: F401
    except ImportError:
        return False
    return True


def pytest_configure(config):
    # the policy loader's cache of packed weights (controllers/policy_cache.py): one per test session,
    # inherited by the nodes and tools the tests start, never the user's
    if "SHEPHERD_CACHE_DIR" not in os.environ:
        os.environ["SHEPHERD_CACHE_DIR"] = _session_cache.enter_context(
            tempfile.TemporaryDirectory(prefix="shepherd-test-cache-")
        )
    if not ros_available():
        if "not ros" not in (config.option.markexpr or ""):
            pytest.exit(
                "the ROS 2 shepherd environment is not set up: run scripts/test (or scripts/setup, then "
                'source scripts/env.sh), or run only the core tests with -m "not ros"',
                returncode=4,
            )
        return
    from domain_coordinator import domain_id as reserve_domain_id

    for key, value in DDS_ENV.items():
        os.environ[key] = value
    os.environ.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; conflicts with the range
    os.environ["ROS_DOMAIN_ID"] = str(_session_domain.enter_context(reserve_domain_id()))


def pytest_ignore_collect(collection_path, config):
    """Without ROS (and with -m "not ros"), modules marked ``ros`` are not even imported."""
    if collection_path.suffix != ".py" or ros_available():
        return None
    marked = re.search(r"^pytestmark = .*pytest\.mark\.ros\b", collection_path.read_text(), re.M)
    return True if marked else None


def pytest_unconfigure(config):
    _session_domain.close()
    _session_cache.close()


@pytest.fixture
def domain_id():
    """A ROS_DOMAIN_ID (1..100) reserved for this test only."""
    from domain_coordinator import domain_id as reserve_domain_id

    with reserve_domain_id() as did:
        yield did


@pytest.fixture
def ros_env(domain_id):
    """Environment dict for ROS subprocesses of this test: own domain, localhost-only, UDPv4."""
    env = dict(os.environ)
    env.update(DDS_ENV)
    env.pop("ROS_LOCALHOST_ONLY", None)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture(scope="session")
def params():
    """The packaged physics parameters (shepherd.yaml); frozen, so one instance serves every test."""
    from shepherd_core.params import load_params

    return load_params()


@pytest.fixture(scope="session")
def training():
    """The packaged training settings (training.yaml): curriculum, 1H-1T limit, reward."""
    from shepherd_core.params import load_training

    return load_training()


@pytest.fixture
def python_exe():
    """The interpreter of the venv (the one running the tests)."""
    return sys.executable


@pytest.fixture(scope="session")
def heading_model(tmp_path_factory):
    """An untrained frame_heading actor (unicycle herders that observe their driving direction) with
    weights scaled up (actions of order v_H), exported with its sidecar: (path, sidecar)."""
    import torch

    from shepherd_core.controllers.policy import export_policy
    from shepherd_core.learn.networks import ActorCritic
    from shepherd_core.params import load_params

    torch.manual_seed(2)
    agent = ActorCritic(load_params(herder_model="unicycle"), features="frame_heading")
    with torch.no_grad():
        for p in agent.actor.parameters():
            p.mul_(30.0)
    path = tmp_path_factory.mktemp("heading") / "m.pt"
    sidecar = export_policy(agent.actor, agent.action_scale, path, {"note": "test", "herder_model": "unicycle"})
    return path, sidecar


def committed_fields(rows: list[dict], committed: list[dict]) -> list[dict]:
    """``rows`` (episode records made now) restricted to the keys of the ``committed`` records they are
    compared with: a record made before a field existed (the contact metrics, t_g_lab_s) stays the
    reference for every field it has."""
    return [{k: row.get(k) for k in ref} for row, ref in zip(rows, committed)] + rows[len(committed) :]
