# The static obstacles of an episode (published once per episode, transient-local QoS).
# Every obstacle is a rounded rectangle of the same size: long side L, short side S, corners
# rounded with radius corner_radius. Frame: "world", lengths in a.u. (paper units).
# Per-obstacle data are flat parallel arrays of length N_O.

std_msgs/Header header    # stamp: simulation time the set applies from; frame_id: "world"
float64[] center_x        # obstacle centre x, a.u., frame world, length N_O
float64[] center_y        # obstacle centre y, a.u., frame world, length N_O
float64 length            # L: length of the long side of every obstacle, a.u.
float64 width             # S: length of the short side of every obstacle, a.u.
float64 corner_radius     # radius of the rounded corners, a.u.
float64[] yaw             # orientation of each obstacle's long side, rad from the world x axis (CCW), length N_O
