# One atomic snapshot of the whole swarm at one simulation step (published once per step).
# Frame: "world" (2-D plane, goal region centred at the origin). Lengths in a.u. (the paper's
# arbitrary units), times in s of simulation time. Per-agent data are flat parallel arrays:
# herder arrays all have length N_H (index i = herder herder_ids[i]), target arrays length N_T.

std_msgs/Header header    # stamp: simulation time of this state; frame_id: "world"
uint32 episode            # episode index (0-based) this state belongs to
uint64 step               # simulation step index within the episode (0 = initial state)
float64 t                 # simulation time of this state, s (= step * dt)

uint32[] herder_ids       # herder ids (the <id> of /herder_<id>/cmd_vel), length N_H
bool[] herder_active      # true if herder i is active (moving) in this step, length N_H
float64[] herder_x        # herder x positions, a.u., frame world, length N_H
float64[] herder_y        # herder y positions, a.u., frame world, length N_H
float64[] herder_yaw      # herder headings, rad from the world x axis (CCW), length N_H (holonomic herders: 0)

float64[] target_x        # target x positions, a.u., frame world, length N_T
float64[] target_y        # target y positions, a.u., frame world, length N_T

float64 chi               # fraction of targets inside the goal region, dimensionless in [0, 1]
float64[] target_yaw       # target headings, rad from the world x axis (CCW), length N_T for robot targets
                           # (the world's target_model: unicycle_robots, the pose bridge's target poses);
                           # empty for point targets (after chi: readers of the fields above are unchanged,
                           # bags recorded before it decode without it)
uint32[] target_ids        # target ids (the <id> of /target_<id>/pose and /target_<id>/cmd_vel), length N_T;
                           # empty: 0 .. N_T - 1 (the world)
bool[] target_active       # false where target j's pose is stale (the pose bridge), length N_T; empty: every
                           # target is current (the world)
