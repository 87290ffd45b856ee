"""Synthetic shepherd stream for the recording tests (stands in for the world and herder nodes).

    python recording_publisher.py --steps 150 --episodes 2 --seed 3 --metrics OUT.jsonl [--period 0.001] [--near]

Runs BatchSim (B = 1, N = 2 herders, M = 6 targets, C = 1 obstacle; vortex herders) for each
episode (seed + e, at most --steps steps; sampled as in Sec. VI, or with --near a fixed layout
with the targets just outside the goal, which the herders gather in ~50-100 steps) and publishes what the world would, on the contract's
topics and QoS: ObstacleSet (latched) at each episode start; per step SwarmState, /clock and one
TwistStamped per herder; EpisodeStatus every 10 steps and done=true at the end; PoseArray and
MarkerArray every 10 steps. Header stamps follow the world's global sim time. Waits for one
subscriber on /swarm/state first, publishes one step per --period s, writes the episode
summaries (MetricsTracker, one JSON line per episode) to --metrics, then lingers 1 s.
Exit 0; 3 if no subscriber appeared within 30 s.
"""
import argparse
import json
import math
import sys
import time

import numpy as np

N_HERDERS, N_TARGETS, N_OBSTACLES = 2, 6, 1


def stamp(ns):
    from builtin_interfaces.msg import Time
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def pose_array(points, st):
    from geometry_msgs.msg import Pose, PoseArray
    msg = PoseArray()
    msg.header.stamp, msg.header.frame_id = st, 'world'
    for x, y in points.tolist():
        p = Pose()
        p.position.x, p.position.y = x, y
        msg.poses.append(p)
    return msg


def near_goal_scenario():
    """Six targets on an arc at radius 5.6 (goal radius 5), two herders behind them, one obstacle far away."""
    from shepherd_core.scenario import Scenario
    a = np.linspace(-0.3, 0.3, N_TARGETS)
    targets = np.stack((5.6 * np.cos(a), 5.6 * np.sin(a)), axis=-1)
    return Scenario(np.array([[-15.0, 0.0]]), np.array([[7.5, -1.0], [7.5, 1.0]]), targets)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--steps', type=int, default=150)
    ap.add_argument('--episodes', type=int, default=1)
    ap.add_argument('--seed', type=int, default=3)
    ap.add_argument('--period', type=float, default=0.001)
    ap.add_argument('--metrics', required=True)
    ap.add_argument('--near', action='store_true', help='targets start just outside the goal (gathered quickly)')
    args = ap.parse_args()

    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rosgraph_msgs.msg import Clock
    from shepherd_core.controllers.vortex import VortexController
    from shepherd_msgs.msg import EpisodeStatus, ObstacleSet, SwarmState
    from shepherd_sim import topics
    from shepherd_core.params import load_params
    from shepherd_core.selection import herder_commands
    from shepherd_core.sim import BatchSim
    from visualization_msgs.msg import Marker, MarkerArray

    rclpy.init()
    node = rclpy.create_node('recording_test_publisher')
    stream, latched = topics.stream_qos(), topics.latched_qos()
    pub = {
        'state': node.create_publisher(SwarmState, topics.STATE, stream),
        'obstacles': node.create_publisher(ObstacleSet, topics.OBSTACLES, latched),
        'status': node.create_publisher(EpisodeStatus, topics.STATUS, stream),
        'herders': node.create_publisher(type(pose_array(np.zeros((0, 2)), stamp(0))), topics.HERDER_POSES, stream),
        'targets': node.create_publisher(type(pose_array(np.zeros((0, 2)), stamp(0))), topics.TARGET_POSES, stream),
        'markers': node.create_publisher(MarkerArray, topics.MARKERS, stream),
        'clock': node.create_publisher(Clock, topics.CLOCK, stream),
    }
    cmd = [node.create_publisher(TwistStamped, topics.herder_cmd_topic(i), stream) for i in range(N_HERDERS)]
    deadline = time.monotonic() + 30.0
    while pub['state'].get_subscription_count() < 1 or any(p.get_subscription_count() < 1 for p in cmd):
        if time.monotonic() > deadline:
            print('recording_publisher: no subscriber', file=sys.stderr)
            return 3
        rclpy.spin_once(node, timeout_sec=0.05)

    params = load_params()
    controller = VortexController(params)
    dt_ns = round(params.dt * 1e9)
    index = 0  # global state index: stamp = index * dt
    with open(args.metrics, 'w') as out:
        for e in range(args.episodes):
            seed = args.seed + e
            if args.near:
                sim = BatchSim(params, [near_goal_scenario()], [np.random.default_rng(seed)], [seed], args.steps)
            else:
                sim = BatchSim.sample(params, N_HERDERS, N_TARGETS, N_OBSTACLES, [seed], max_steps=args.steps)
            obs = ObstacleSet()
            obs.header.stamp, obs.header.frame_id = stamp(index * dt_ns), 'world'
            c, yaw = sim.obstacles.centers[0], sim.obstacles.yaw[0]
            obs.center_x, obs.center_y, obs.yaw = c[:, 0].tolist(), c[:, 1].tolist(), yaw.tolist()
            obs.length, obs.width, obs.corner_radius = params.obstacle_length, params.obstacle_width, params.corner_radius
            pub['obstacles'].publish(obs)
            k = 0
            while True:
                st = stamp(index * dt_ns)
                h, t = sim.herders[0], sim.targets[0]
                done = bool(sim.done[0])
                msg = SwarmState(episode=e, step=k, t=k * params.dt, chi=float(sim.chi[0]))
                msg.header.stamp, msg.header.frame_id = st, 'world'
                msg.herder_ids, msg.herder_active = list(range(N_HERDERS)), [True] * N_HERDERS
                msg.herder_x, msg.herder_y = h[:, 0].tolist(), h[:, 1].tolist()
                msg.target_x, msg.target_y = t[:, 0].tolist(), t[:, 1].tolist()
                pub['state'].publish(msg)
                pub['clock'].publish(Clock(clock=st))
                if k % 10 == 0 or done:
                    m = sim.metrics
                    status = EpisodeStatus(episode=e, seed=args.seed + e, step=k, t=k * params.dt, chi=float(m.chi[0]),
                                           done=done, success=bool(m.gathered[0]),
                                           gathering_time=float(m.gathering_step[0] * params.dt) if m.gathered[0] else math.nan,
                                           mean_path_length=float(m.path[0].mean()))
                    status.header.stamp, status.header.frame_id = st, 'world'
                    pub['status'].publish(status)
                    pub['herders'].publish(pose_array(h, st))
                    pub['targets'].publish(pose_array(t, st))
                    marker = Marker(type=Marker.SPHERE_LIST, ns='targets')
                    marker.header.stamp, marker.header.frame_id = st, 'world'
                    pub['markers'].publish(MarkerArray(markers=[marker]))
                if done:
                    break
                u = herder_commands(controller, sim.herders, sim.targets, sim.obstacles, params)
                for i in range(N_HERDERS):
                    tw = TwistStamped()
                    tw.header.stamp, tw.header.frame_id = st, 'world'
                    tw.twist.linear.x, tw.twist.linear.y = float(u[0, i, 0]), float(u[0, i, 1])
                    cmd[i].publish(tw)
                sim.step(u)
                index += 1
                k += 1
                time.sleep(args.period)
            index += 1
            out.write(json.dumps({'episode': e, **sim.summaries()[0].as_dict()}) + '\n')
            out.flush()
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
