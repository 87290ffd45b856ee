# shepherd: how a unicycle herder (shepherd.yaml: herder_model: unicycle) turns the holonomic
# velocity u (a.u./s) that its driving policy, the vortex heuristic or an idle rule commands into
# (v, omega): shepherd_core/unicycle.py (track). Read by the herder side only (evaluator, herder
# node); the world integrates (v, omega). Measured: experiments/unicycle/README.md, docs/real-robots.md.
#   law: point_offset: track the point P = (x, y) + offset * (cos theta, sin theta) ahead of the
#          axle (near-identity / feedback linearisation): v = u . e, omega = (u . n) / offset,
#          e = (cos theta, sin theta), n = (-sin theta, cos theta); then saturate.
#        heading: turn towards u at omega = heading_gain * (heading error), v = |u| cos(error).
#   reverse: true: drive backwards when u points behind the axle (u . e < 0), tracking the point
#     behind it, so the robot never turns by more than 90 deg.
#   reverse_hysteresis: h in [0, 0.99]: with reverse, a robot going forwards turns to backwards
#     only when u . e < -h |u| (u more than acos(-h) from its heading) and back when u . e > h |u|;
#     each herder remembers its own driving direction (0: flip at 90 deg, no memory).
#   slow_on_turn: true: where a limit would clip v or omega, both are scaled by one factor
#     k = min(1, v_max/|v|, omega_max/|omega|): the robot keeps the commanded curvature and slows
#     down to turn instead of overshooting (point_offset: the tracked point moves along u).
#   observe: the herder position the policy and the target selection see: axle (the robot's
#     centre, what the world publishes) or offset (the tracked point P: ahead of the axle, or
#     behind it while reversing; the target selection sees the point ahead, which every herder
#     can compute from the published yaw).
#   command_limit: how the driving policy's output is limited to v_H before the law: box (each
#     axis, the paper's; directions snap towards the diagonals) or disc (the norm, the direction
#     the network gives is kept).
law: point_offset
offset: 0.5               # a.u.
reverse: true              # with the hysteresis below (experiments/unicycle/README.md)
reverse_hysteresis: 0.5    # flip at 120 deg off the driving direction
slow_on_turn: false
heading_gain: 10.0        # 1/s (heading law only)
observe: offset           # measured best (experiments/unicycle/README.md)
command_limit: disc
