"""Node parameters are read once at start, so changing them at run time is refused (in-process rclpy).

Before, ``ros2 param set /world beta 4`` reported success and changed nothing.
"""

from __future__ import annotations

import dataclasses

import pytest

pytestmark = pytest.mark.ros


@pytest.fixture
def node():
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    n = rclpy.create_node("world", context=context)
    yield n
    n.destroy_node()
    context.try_shutdown()


def test_world_parameters_are_read_only(node):
    from rclpy.parameter import Parameter

    from shepherd_core.params import Params
    from shepherd_sim.world_config import RunConfig, declare_params

    params, _ = declare_params(node)
    names = (
        [f.name for f in dataclasses.fields(Params)] + [f.name for f in dataclasses.fields(RunConfig)] + ["params_file"]
    )
    for name in names:
        assert node.describe_parameter(name).read_only, name
    result = node.set_parameters([Parameter("beta", Parameter.Type.DOUBLE, params.beta + 1.0)])[0]
    assert not result.successful and "read-only" in result.reason
    assert node.get_parameter("beta").value == params.beta
    assert not node.set_parameters([Parameter("num_herders", Parameter.Type.INTEGER, 3)])[0].successful


def test_herder_parameters_are_read_only(node):
    from rclpy.parameter import Parameter

    from shepherd_herder.herder_node import HerderConfig, declare_herder_params

    cfg = declare_herder_params(node, "vortex")
    assert cfg.controller == "vortex" and cfg.sensing_radius == 0.0
    for name in [f.name for f in dataclasses.fields(HerderConfig) if f.name != "safety"]:
        assert node.describe_parameter(name).read_only, name
    for name in ("state_timeout_s", "require_estop"):  # the safety settings (shepherd_sim.safety)
        assert node.describe_parameter(name).read_only, name
    result = node.set_parameters([Parameter("sensing_radius", Parameter.Type.DOUBLE, 5.0)])[0]
    assert not result.successful and node.get_parameter("sensing_radius").value == 0.0
