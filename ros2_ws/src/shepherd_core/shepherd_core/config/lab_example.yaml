# shepherd lab layout: where the goal and the obstacles are in a real lab, for the pose bridge
# (`ros2 run shepherd_sim pose_bridge --ros-args -p layout_file:=config/lab_example.yaml`).
# Lengths in metres in the motion-capture frame `frame`, angles in rad. The bridge converts
# p_au = (p_m - goal) / scale at the boundary; the herders keep working in a.u. with the goal at the
# origin. Reference: docs/real-robots.md, "Poses from a lab". Unknown keys are refused.

frame: mocap               # frame_id every pose must carry (others are rejected, counted)

# Metres per a.u.: give `scale` (m/a.u.) or `robot_max_speed` (m/s, scale = k robot_max_speed / v_H
# with k the params file's time_scale), not both. The natural default maps the robot's top speed to
# v_H = 8 a.u. per policy second: at k = 1 a TurtleBot3 Burger (0.22 m/s) gives 0.0275 m/a.u., a goal
# of radius rho_G = 5 a.u. = 0.1375 m and an arena of radius R = 25 a.u. = 0.6875 m; k times larger
# at time_scale k (docs/real-robots.md, "Time scale, scale and bodies").
robot_max_speed: 0.22

goal: {x: 1.5, y: 1.0}     # centre of the goal disc, m (the a.u. origin)

# Rounded rectangles of shepherd.yaml's size L x S = 10 x 1 a.u. (0.275 x 0.0275 m here); length and
# width are optional and, if given, must equal L and S times the scale within 1%. yaw: angle of the
# long side from the frame's x axis. None may overlap the goal disc.
obstacles:
  - {x: 1.5, y: 0.67, yaw: 0.0, length: 0.275, width: 0.0275}       # 12 a.u. below the goal, facing it
  - {x: 1.775, y: 1.22, yaw: 2.2455, length: 0.275, width: 0.0275}  # at (10, 8) a.u., facing the goal

herders: [0, 1, 2]         # poses on /herder_<id>/pose; the herders' --id
targets: [0, 1, 2, 3, 4]   # poses on /target_<id>/pose
