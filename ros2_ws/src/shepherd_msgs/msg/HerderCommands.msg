# The commands of the herders that run in one process, answering one SwarmState: one message per
# state per herder process instead of one TwistStamped per herder (/swarm/commands). The world
# tells the herders apart by herder_ids; each command is exactly what that herder's own cmd_vel
# TwistStamped would carry. Frame: "world"; velocities in a.u./s, angular rates in rad/s.
# Per-herder data are flat parallel arrays of length K.

std_msgs/Header header    # stamp: the answered SwarmState's stamp (copied); frame_id: "world"
uint32[] herder_ids       # the herders these commands belong to, length K
float64[] linear_x        # holonomic: x velocity in the world frame; unicycle: forward speed v, length K
float64[] linear_y        # holonomic: y velocity in the world frame; unicycle: 0, length K
float64[] angular_z       # holonomic: 0; unicycle: turn rate omega (CCW), length K
