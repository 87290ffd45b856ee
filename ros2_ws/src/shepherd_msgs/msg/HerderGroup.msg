# A herder process announcing the herders it runs (latched: transient local, /swarm/herder_groups),
# so the world knows which herder ids one state reader serves and where their answers come from.
# The herders do not read each other's announcements (they never message each other).

std_msgs/Header header    # stamp: when the process started (its ROS clock); frame_id: "world"
string name               # fully qualified name of the process's node, e.g. /herders_0
uint32[] herder_ids       # the herders this process answers for
bool group_commands       # true: all answers in one HerderCommands on /swarm/commands; false: each on its cmd_vel
