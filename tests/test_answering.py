"""The herder processes' answering loop (shepherd_herder.answering.Herders), driven without a ROS graph.

One node, states fed as CDR bytes, the published answers captured: one HerderCommands per state for
a group, each command what that herder alone computes; unicycle answers are the tracking law's
(v, omega) with linear_y = 0; a herder the state marks inactive, and every herder under the
e-stop, answers zero.
"""

import numpy as np
import pytest

pytestmark = pytest.mark.ros


@pytest.fixture
def answering():
    """(make(params, ids, **kw) -> (Herders, answers list)); rclpy in its own context."""
    import rclpy

    from shepherd_core import registry
    from shepherd_core.params import load_herding
    from shepherd_herder.answering import Herders
    from shepherd_sim import conversions

    context = rclpy.Context()
    rclpy.init(context=context)
    nodes = []

    def make(params, ids, **kw):
        node = rclpy.create_node(f"answering_test_{len(nodes)}", context=context)
        nodes.append(node)
        controller, _ = registry.make_controller("vortex", params)
        herders = Herders(node, ids, controller, params, None, load_herding(), **kw)
        answers = []
        herders.link.publish = lambda pub, data: answers.append(conversions.herder_commands_of_cdr(data))
        return herders, answers

    yield make
    for node in nodes:
        node.destroy_node()
    rclpy.shutdown(context=context)


def feed(herders, sim, params, active=None, step=0):
    from shepherd_sim import conversions

    n = sim.herders.shape[1]
    centers, yaw = sim.obstacles.centers[0], sim.obstacles.yaw[0]
    herders.on_obstacles(conversions.obstacle_set_msg(0, centers, yaw, params))
    state = conversions.SwarmArrays(
        0,
        0,
        step,
        0.0,
        np.arange(n),
        np.ones(n, bool) if active is None else active,
        sim.herders[0],
        sim.targets[0],
        0.0,
        herder_yaw=sim.yaw[0],
    )
    herders.on_state(conversions.swarm_state_cdr(state))
    return state


def test_group_answers_once_with_each_herders_own_command(answering, params):
    from shepherd_core.sim import BatchSim

    sim = BatchSim.sample(params, 6, 30, 2, [4])
    herders, answers = answering(params, [1, 4, 5])
    state = feed(herders, sim, params)
    [(ns, ids, linear, angular)] = answers
    assert ns == state.stamp_ns and ids.tolist() == [1, 4, 5] and not angular.any()
    for k, i in enumerate((1, 4, 5)):
        alone, alone_answers = answering(params, [i])
        feed(alone, sim, params)
        assert np.array_equal(alone_answers[0][2][0], linear[k])


def test_unicycle_answers_are_the_tracking_law(answering, params):
    from shepherd_core.params import load_tracking
    from shepherd_core.selection import group_commands
    from shepherd_core.sim import BatchSim
    from shepherd_core.unicycle import observed_positions, track

    uni = params.replace(herder_model="unicycle")
    sim = BatchSim.sample(uni, 4, 20, 1, [2])
    herders, answers = answering(uni, [0, 1, 2, 3])
    feed(herders, sim, uni)
    [(_, ids, linear, angular)] = answers
    tracking = load_tracking()
    seen = observed_positions(sim.herders, sim.yaw, tracking)
    u = group_commands(
        np.arange(4), herders.controller, seen, sim.targets, sim.obstacles, uni, None, None, herders.herding, 0.0
    )
    vw = track(u, sim.yaw[0], tracking, uni.unicycle_v_max, uni.omega_max)
    assert np.array_equal(linear[:, 0], vw[:, 0]) and np.array_equal(angular, vw[:, 1])
    assert not linear[:, 1].any() and np.abs(angular).max() <= uni.omega_max and angular.any()


def test_inactive_herder_and_estop_answer_zero(answering, params):
    from std_msgs.msg import Bool

    from shepherd_core.sim import BatchSim

    sim = BatchSim.sample(params, 3, 10, 1, [1])
    herders, answers = answering(params, [0, 1, 2])
    feed(herders, sim, params, active=np.array([True, False, True]))
    linear = answers[-1][2]
    assert not linear[1].any() and linear[0].any() and linear[2].any()
    herders.on_estop(Bool(data=True))
    feed(herders, sim, params, step=1)
    assert not answers[-1][2].any()
    herders.on_estop(Bool(data=False))
    feed(herders, sim, params, step=2)
    assert answers[-1][2][0].any()


def test_ids_missing_from_the_state_are_not_answered(answering, params):
    from shepherd_core.sim import BatchSim

    sim = BatchSim.sample(params, 4, 10, 1, [5])
    herders, answers = answering(params, [7, 2])
    feed(herders, sim, params)
    [(_, ids, linear, _)] = answers
    assert ids.tolist() == [2] and linear.shape == (1, 2) and herders.warned_missing == {7}


def test_guarded_answers_are_the_evaluators(answering, params):
    """With bodies the herder node's answer is the evaluator's closed loop (guard and shifted observation)."""
    from shepherd_core.rollout import closed_loop_commands
    from shepherd_core.params import load_herding
    from shepherd_core.sim import BatchSim

    bodies = params.replace(herder_radius=0.3, target_radius=0.3)
    sim = BatchSim.sample(bodies, 4, 12, 1, [3])
    sim.herders[0, 1] = sim.herders[0, 0] + [0.7, 0.1]  # two herders and a target in each other's guard range
    sim.targets[0, 0] = sim.herders[0, 0] + [-0.5, 0.6]
    herders, answers = answering(bodies, [0, 1, 2, 3])
    feed(herders, sim, bodies)
    [(_, ids, linear, _)] = answers
    expected = closed_loop_commands(
        herders.controller,
        sim.herders,
        sim.yaw,
        sim.targets,
        sim.obstacles,
        bodies,
        0.0,
        None,
        None,
        herding=load_herding(),
    )
    assert np.array_equal(linear, expected[0])
    points = closed_loop_commands(
        herders.controller,
        sim.herders,
        sim.yaw,
        sim.targets,
        sim.obstacles,
        bodies,
        0.0,
        None,
        None,
        herding=load_herding(collision_guard="none"),
    )
    assert not np.array_equal(points[0, :2], expected[0, :2])  # the guard acted on the close pair
