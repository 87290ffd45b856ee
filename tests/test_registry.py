"""A controller or idle rule is one module plus one registry line: a toy of each, registered here,
runs through the batch evaluator and through the herder node's code path (its Herder answering a
SwarmState), with no other edit."""

from __future__ import annotations

import numpy as np
import pytest

from shepherd_core import registry
from shepherd_core.evaluation.evaluate import EvalConfig, run_evaluation
from shepherd_core.params import ParamsError, load_herding, load_params
from shepherd_core.registry import ControllerSpec, IdleRuleSpec

TOY_SPEED = 0.5  # a.u./s


def toy_controller(params, model_path=None):
    """Factory of a toy controller: every herder drives straight to the goal at TOY_SPEED."""

    def drive(obs: np.ndarray) -> np.ndarray:
        h = obs[:, 0:2]
        return -TOY_SPEED * h / np.maximum(np.hypot(h[:, :1], h[:, 1:]), 1e-9)

    return drive, None


def toy_stop(commands, herders, targets, idle, times, params, herding, sensing_radius):
    """A toy idle rule: an idle herder stands still, or drifts at ``toy_drift`` a.u./s along +x."""
    commands[idle] = np.array([herding.toy_drift, 0.0])


@pytest.fixture
def toys(monkeypatch):
    monkeypatch.setitem(
        registry.CONTROLLERS,
        "toy",
        ControllerSpec("toy", "toy controller", f"{__name__}:toy_controller", needs_model=False),
    )
    monkeypatch.setitem(
        registry.IDLE_RULES,
        "toy_stop",
        IdleRuleSpec("toy_stop", "stand still", f"{__name__}:toy_stop", {"toy_drift": (0.0, 1.0, True)}),
    )


def test_an_idle_rule_declares_its_settings(toys):
    with pytest.raises(ParamsError, match="missing parameter 'toy_drift' \\(idle rule toy_stop\\)"):
        load_herding(idle_behavior="toy_stop")
    herding = load_herding(idle_behavior="toy_stop", toy_drift=0.25)
    assert herding.toy_drift == 0.25 and herding.as_dict()["toy_drift"] == 0.25
    with pytest.raises(ParamsError, match="out of range"):
        load_herding(idle_behavior="toy_stop", toy_drift=2.0)


def test_toy_rule_needs_its_setting_in_the_evaluator(toys):
    toy = dict(controllers=("toy",), max_steps=60, workers=1, idle_behavior="toy_stop")
    cfg = EvalConfig(herders=3, targets=10, obstacles=1, episodes=2, seed=3, **toy)
    with pytest.raises(ParamsError, match="toy_drift"):
        run_evaluation(cfg, load_params(), progress=False)  # the packaged herding.yaml lacks the toy rule's setting


def test_toy_controller_and_idle_rule_run_through_the_evaluator_cli(toys, monkeypatch, tmp_path):
    from shepherd_core.evaluation import evaluate

    herding_file = tmp_path / "herding.yaml"
    herding_file.write_text("idle_behavior: follow\nfollow_standoff: 3.0\nsweep_period: 20.0\ntoy_drift: 0.0\n")
    monkeypatch.setattr("shepherd_core.params.DEFAULT_HERDING_FILE", herding_file)
    out = tmp_path / "eval"
    argv = "--herders 3 --targets 10 --obstacles 1 --episodes 2 --seed 3 --max-steps 60 --workers 1".split()
    argv += ["--controller", "toy", "--idle-behavior", "toy_stop", "--out", str(out), "--no-progress"]
    assert evaluate.main(argv) == 0
    report = evaluate.read_results(out / "results.json")
    assert [r["steps"] for r in report["controllers"]["toy"]["episodes"]] == [60, 60]
    assert report["setup"]["herding"]["idle_behavior"] == "toy_stop"


@pytest.mark.ros
def test_toy_controller_and_idle_rule_run_through_the_herder_node(toys):
    import rclpy
    from rclpy.serialization import serialize_message

    from shepherd_core.sim import BatchSim
    from shepherd_herder.herder_node import Herder, make_controller
    from shepherd_sim import conversions

    params = load_params()
    controller, what = make_controller("toy", "", params)
    assert what == "toy controller"
    herding = load_herding(idle_behavior="toy_stop", toy_drift=0.25)
    sim = BatchSim.sample(params, 2, 1, 1, [3], max_steps=10)
    herders = sim.herders[0].copy()
    targets = (
        np.array([[40.0, 0.0]]) if herders[0, 0] < 0 else np.array([[-40.0, 0.0]])
    )  # herder 0 may have it: herder 1 is idle or not
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        answers, nodes = {}, []
        for hid in (0, 1):
            node = rclpy.create_node(f"toy_herder_{hid}", context=context)
            nodes.append(node)
            herder = Herder(node, hid, controller, params, None, herding)
            herder.link.publish = lambda pub, data, hid=hid: answers.__setitem__(
                hid, conversions.command_of_cdr(data)[1]
            )
            centers, yaw = sim.obstacles.centers[0], sim.obstacles.yaw[0]
            herder.on_obstacles(conversions.obstacle_set_msg(0, centers, yaw, params))
            state = conversions.SwarmArrays(
                0, 0, 0, 0.0, np.array([0, 1]), np.array([True, True]), herders, targets, 0.0
            )
            herder.on_state(serialize_message(conversions.swarm_state_msg(state)))
        for node in nodes:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    from shepherd_core.selection import select_targets

    _, has = select_targets(herders[None], targets[None], params)
    for hid in (0, 1):
        expected = (
            controller(np.concatenate((herders[hid], targets[0], centers[0]))[None])[0]
            if has[0, hid]
            else np.array([0.25, 0.0])
        )
        assert np.allclose(answers[hid], expected), (hid, answers)
    assert not has[0].all()  # one of the two is idle: the toy rule answered for it
