"""Synthetic shepherd stream for the recording tests (stands in for the world and herder nodes).

    python recording_publisher.py --steps 150 --episodes 2 --seed 3 --metrics OUT.jsonl [--period 0.001] [--near]

Runs BatchSim (B = 1, N = 2 herders, M = 6 targets, C = 1 obstacle; vortex herders) for each
episode (seed + e, at most --steps steps; sampled as in Sec. VI, or with --near a fixed layout
with the targets just outside the goal, which the herders gather in ~50-100 steps) and publishes what the world
would, on the contract's topics and QoS: ObstacleSet (latched) at each episode start; per step SwarmState, /clock
and one TwistStamped per herder; EpisodeStatus every 10 steps and done=true at the end; PoseArray and
MarkerArray every 10 steps. Header stamps follow the world's global sim time. Waits for one
subscriber on /swarm/state first, publishes one step per --period s, writes the episode
summaries (MetricsTracker, one JSON line per episode) to --metrics, then lingers 1 s.
Exit 0; 3 if no subscriber appeared within 30 s.
"""

import argparse
import json
import sys
import time

import numpy as np

N_HERDERS, N_TARGETS, N_OBSTACLES = 2, 6, 1


def near_goal_scenario():
    """Six targets on an arc at radius 5.6 (goal radius 5), two herders behind them, one obstacle far away."""
    from shepherd_core.scenario import Scenario

    a = np.linspace(-0.3, 0.3, N_TARGETS)
    targets = np.stack((5.6 * np.cos(a), 5.6 * np.sin(a)), axis=-1)
    return Scenario(np.array([[-15.0, 0.0]]), np.array([[7.5, -1.0], [7.5, 1.0]]), targets)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--period", type=float, default=0.001)
    ap.add_argument("--metrics", required=True)
    ap.add_argument("--near", action="store_true", help="targets start just outside the goal (gathered quickly)")
    args = ap.parse_args()

    import rclpy
    from geometry_msgs.msg import PoseArray, TwistStamped
    from rosgraph_msgs.msg import Clock
    from shepherd_core.controllers.vortex import VortexController
    from shepherd_msgs.msg import EpisodeStatus, HerderCommands, HerderGroup, ObstacleSet, SwarmState
    from shepherd_sim import conversions, topics
    from shepherd_sim.views import pose_array
    from shepherd_core.params import load_params
    from shepherd_core.selection import herder_commands
    from shepherd_core.sim import BatchSim
    from visualization_msgs.msg import Marker, MarkerArray

    rclpy.init()
    node = rclpy.create_node("recording_test_publisher")
    stream, latched = topics.stream_qos(), topics.latched_qos()
    pub = {
        "state": node.create_publisher(SwarmState, topics.STATE, stream),
        "obstacles": node.create_publisher(ObstacleSet, topics.OBSTACLES, latched),
        "status": node.create_publisher(EpisodeStatus, topics.STATUS, stream),
        "herders": node.create_publisher(PoseArray, topics.HERDER_POSES, stream),
        "targets": node.create_publisher(PoseArray, topics.TARGET_POSES, stream),
        "markers": node.create_publisher(MarkerArray, topics.MARKERS, stream),
        "clock": node.create_publisher(Clock, topics.CLOCK, stream),
        "commands": node.create_publisher(HerderCommands, topics.COMMANDS, stream),
        "groups": node.create_publisher(HerderGroup, topics.HERDER_GROUPS, topics.roster_qos()),
    }
    pub["groups"].publish(HerderGroup(name="/recording_test_publisher", herder_ids=list(range(N_HERDERS))))
    cmd = [node.create_publisher(TwistStamped, topics.herder_cmd_topic(i), stream) for i in range(N_HERDERS)]
    deadline = time.monotonic() + 30.0
    while pub["state"].get_subscription_count() < 1 or any(p.get_subscription_count() < 1 for p in cmd):
        if time.monotonic() > deadline:
            print("recording_publisher: no subscriber", file=sys.stderr)
            return 3
        rclpy.spin_once(node, timeout_sec=0.05)

    params = load_params()
    controller = VortexController(params)
    dt_ns = round(params.dt * 1e9)
    index = 0  # global state index: stamp = index * dt
    with open(args.metrics, "w") as out:
        for e in range(args.episodes):
            seed = args.seed + e
            if args.near:
                sim = BatchSim(params, [near_goal_scenario()], [np.random.default_rng(seed)], [seed], args.steps)
            else:
                sim = BatchSim.sample(params, N_HERDERS, N_TARGETS, N_OBSTACLES, [seed], max_steps=args.steps)
            pub["obstacles"].publish(
                conversions.obstacle_set_msg(index * dt_ns, sim.obstacles.centers[0], sim.obstacles.yaw[0], params)
            )
            k = 0
            while True:
                ns = index * dt_ns
                st = conversions.ns_to_stamp(ns)
                h, t = sim.herders[0], sim.targets[0]
                done = bool(sim.done[0])
                pub["state"].publish(
                    conversions.swarm_state_msg(
                        conversions.SwarmArrays(
                            stamp_ns=ns,
                            episode=e,
                            step=k,
                            t=k * params.dt,
                            herder_ids=np.arange(N_HERDERS),
                            herder_active=np.ones(N_HERDERS, dtype=bool),
                            herders=h,
                            targets=t,
                            chi=float(sim.chi[0]),
                        )
                    )
                )
                pub["clock"].publish(conversions.clock_msg(ns))
                if k % 10 == 0 or done:
                    pub["status"].publish(
                        conversions.episode_status_msg(ns, e, args.seed + e, k, params.dt, sim.metrics, 0, done)
                    )
                    pub["herders"].publish(pose_array(h, st))
                    pub["targets"].publish(pose_array(t, st))
                    marker = Marker(type=Marker.SPHERE_LIST, ns="targets")
                    marker.header.stamp, marker.header.frame_id = st, "world"
                    pub["markers"].publish(MarkerArray(markers=[marker]))
                if done:
                    break
                u = herder_commands(controller, sim.herders, sim.targets, sim.obstacles, params)
                for i in range(N_HERDERS):
                    cmd[i].publish(conversions.command_msg(st, u[0, i]))
                pub["commands"].publish(conversions.herder_commands_cdr(ns, np.arange(N_HERDERS), u[0]))
                sim.step(u)
                index += 1
                k += 1
                time.sleep(args.period)
            index += 1
            out.write(json.dumps({"episode": e, **sim.summaries()[0].as_dict()}) + "\n")
            out.flush()
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
