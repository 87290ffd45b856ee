# Progress and outcome of one episode (published during the episode and once when it ends).
# Frame: "world"; lengths in a.u. (paper units), times in s of simulation time.

std_msgs/Header header    # stamp: simulation time of this status; frame_id: "world"
uint32 episode            # episode index (0-based)
uint64 seed               # random seed that generated this episode's initial conditions
uint64 step               # simulation step index the status refers to
float64 t                 # simulation time, s
float64 chi               # fraction of targets inside the goal region, dimensionless in [0, 1]
bool done                 # true once the episode has ended (gathered or out of time)
bool success              # true if all targets were gathered (chi reached 1) before the time limit
float64 gathering_time    # simulation time at which all targets were gathered, s; NaN if not gathered
float64 mean_path_length  # mean over herders of the distance each herder travelled so far, a.u.
