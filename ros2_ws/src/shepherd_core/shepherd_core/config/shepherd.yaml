# shepherd: every physical and scenario parameter, in one place (what the world node, the
# herder node and the evaluator read). Reward gains, the training curriculum and the 1H-1T
# episode limit are in training.yaml next to this file.
# Units are the paper's arbitrary units (a.u.) for length and seconds of simulated time.
# Values marked "Table I" are the paper's (Punzo et al., Table I); the rest are our choices
# where the paper is silent, each with its reason. The loader (shepherd_core/params.py)
# rejects unknown keys, wrong types and out-of-range values.

# --- Table I ---------------------------------------------------------------
goal_radius: 5.0          # rho_G, radius of the goal disc centred at the origin (Table I)
domain_radius: 25.0       # R, initial positions and obstacle centres lie in this disc (Table I)
obstacle_length: 10.0     # L, long side of each rectangular obstacle (Table I)
obstacle_width: 1.0       # S, short side (Table I)
beta: 3.0                 # herder->target repulsion gain (Table I)
diffusion: 0.1            # D, target diffusion coefficient (Table I)
interaction_radius: 2.5   # lambda, herder->target interaction radius (Table I)
obstacle_activation: 3.0  # d_o*, obstacle potential activation distance / safety distance (Table I)
herder_speed: 8.0         # v_H, max herder velocity per axis (Table I)
target_speed: 7.5         # v_T, max deterministic target velocity per axis (Table I)
dt: 0.01                  # Euler-Maruyama time step, s (Table I caption)
chi_star: 1.0             # success when the fraction of targets in the goal reaches this (Sec. III)

# --- Choices where the paper is silent -------------------------------------
# Obstacle gain k_o of U_k = 0.5 k_o (1/s - 1/d_o*)^2. The authors' related code uses 3;
# with 3 the repulsion exceeds v_T within ~0.5 of the surface, so it only prevents contact.
obstacle_gain: 3.0
# Radius of the rounded ("smoothed") corners; must be <= S/2. 0.25 keeps the shape close
# to the paper's rectangle while making the signed distance C^1 at the corners.
corner_radius: 0.25
# The potential is singular at the surface; distances below this are clamped so the force
# stays finite (and an agent numerically inside an obstacle is pushed out along the
# signed-distance gradient, then projected onto the surface at the end of the step).
min_surface_distance: 0.05
# Extra clearance between an obstacle's boundary and the goal disc. 0: obstacles may come
# right up to the goal but never overlap it (the paper samples centres in the disc of
# radius R and says nothing about the goal; an obstacle inside the goal would make chi*=1
# unreachable).
goal_clearance: 0.0
# Rejection sampling budget for obstacle layouts; beyond it the request is infeasible.
layout_max_tries: 2000

# --- Episode limit -----------------------------------------------------------
# Multi-agent episodes: the paper reports t_g = 9.49e3 +- 3.38e3 steps for 10H-100T, so
# the limit must sit well above mean + 3 std.
episode_steps_multi: 30000


# --- Herder kinematics (herders that drive real robots: docs/real-robots.md) ---
# holonomic: the paper's velocity-saturated point, H += {{u}_vH + F_o(H)}_vH dt.
# unicycle: a differential-drive robot with state (x, y, theta) and inputs v in
#   [-v_max, v_max] (a.u./s, along its heading) and omega in [-omega_max, omega_max] (rad/s),
#   integrated exactly over each step (constant inputs: an arc). A robot feels no virtual
#   obstacle potential: F_o does not act on it; one that ends a step inside an obstacle is
#   projected onto the surface (contact), as every agent is. Initial headings: uniform in
#   [-pi, pi) from a stream of their own (sim.initial_headings), so the positions and the noise
#   are those of the holonomic episode of the same seed. How the herder turns its holonomic
#   command into (v, omega): unicycle.yaml next to this file.
herder_model: holonomic
omega_max: 2.84           # rad/s of lab time (time_scale below), a TurtleBot3 Burger's top turn rate
unicycle_speed: 0.0       # v_max in a.u./s; 0: v_H (herder_speed), a Burger's 0.22 m/s at 1 a.u. = 0.22/8 m

# --- Walls (the SINCRO group's open-field setting) ------------------------------
# Half width a of a square arena [-a, a]^2 centred on the goal: every agent ends each step clipped
# into it (after the obstacle projection), as in stefanocovone/shepherding's 50 x 50 region.
# 0: no walls, the unbounded plane of the paper. Must be 0 or >= domain_radius.
arena_half_width: 0.0

# --- A lab: time scale, robot bodies, robot targets (docs/real-robots.md) ------
# Time scale k >= 1: lab time = k x the policy's time. The core integrates in the policy's time
# (dt, v_H, v_T, D as in Table I); k acts only at the boundary: the world's period and clock run
# k times slower and its reported times are multiplied by k, published speeds are divided by k,
# and omega_max (given in lab seconds) is k x omega_max in the policy's time. With holonomic
# herders an episode is the same trajectory at every k, k times slower.
time_scale: 1.0
# Body radii, a.u. (the lab YAML gives metres). 0: the paper's points (every record is made with 0).
# With radii set, obstacles are inflated by each body's radius for its repulsion and projection,
# bodies closer than r_i + r_j + contact_margin repel each other (targets: from targets and
# herders), and the herders' collision guard (herding.yaml) is on by default.
herder_radius: 0.0
target_radius: 0.0
# The repulsion k_c (r_i + r_j + m - d) along the pair's axis, saturated at v_T on its own, is added to
# the target's saturated drift (a target the herders push at v_T still gives way to a body it touches).
# Screened at r = 0.3 with the guard (experiments/bodies/README.md, seeds 0..): a wider margin m keeps
# the targets apart but spreads the gathered flock (100 bodies fill a third of the goal's area):
# 10H-100T C=3 target-target contact in 72% / 8.1% / 2.8% of steps at m = 0.1 / 0.2 / 0.25 (k_c 50),
# t_g 1.23 / 1.34 / 1.46x points; 5H-10T C=1 0.44% / 0.014% at m = 0.1 / 0.2, t_g 1.10x.
contact_gain: 50.0        # 1/s: the contact repulsion's speed per a.u. of overlap of the margin
contact_margin: 0.25      # a.u. beyond r_i + r_j where the contact repulsion starts
# Targets: points (the paper's diffusing points) or unicycle_robots (differential-drive robots
# that track the target law's velocity, diffusion included, through the herders' point-offset law
# (unicycle.yaml) and limits (v_max, omega_max x time_scale), commanded at target_command_rate Hz
# of lab time and held in between; kernels/robots.py). The noise velocity
# target_noise_gain x sqrt(2 D / T_n) x xi is held over T_n = 1 / target_command_rate s of the
# policy's time (the same at every k) and scaled so that the robots' effective diffusion matches D.
# The gain depends on k (the robot's turn rate in the policy's time): 1.44 gives D within 3% at
# k = 1, a Burger at k = 11 needs 1.23 (python -m shepherd_core.studies.robot_diffusion --calibrate).
target_model: points
target_command_rate: 10.0 # Hz of lab time
target_noise_gain: 1.44
# The robot targets' collision guard (their drivers are part of the targets' physics, so it is set
# here, not in herding.yaml): each target's driver, at its command steps, passes its nominal velocity
# (target law + noise) through the herders' barrier certificates (kernels/guard.py guard_body, the
# same kernel) before the point-offset tracking: h = |P - X_j|^2 - (r + r_j + margin)^2 for every
# other target and every herder j within target_guard_range, from the poses at the command step;
# P is the point the driver tracks, its radius grown by the offset (as the unicycle herders' guard
# does), the others seen as their bodies at their centres (kernels/robots.py).
#   none: no guard; barrier: the guard; auto: barrier for unicycle_robots with bodies (a radius > 0).
# Point targets never run it (every record with points or without radii is unchanged).
target_guard: auto
target_guard_margin: 0.25 # a.u. beyond r_i + r_j (the herders' guard_margin)
target_guard_gain: 50.0   # 1/s, gamma in (0, 100]; capped at 1 / (command period) s so that the certificate
                          # holds over the held command (k = 11: period 0.01 s, 50; k = 1: 0.1 s, 10)
target_guard_range: 3.0   # a.u.: bodies whose centre is farther are ignored
# Responsibility a_j toward herders, in [0, 1] (toward other targets it is 1/2: they run the same
# guard on the same poses). The herders' guard already takes 1 toward targets; 1/2 here means a
# target robot does not rely on the herders alone (a stopped herder, or one without the guard, is
# still kept apart: against a static body the certificate holds at gain a gamma), while it never
# brakes its flight from a herder (the law moves it away). 0: rely on the herders (no herder rows).
target_guard_herders: 0.5
# A lab's loop delay tau, lab s: from a pose's capture to the robot doing the command (mocap
# latency + its period + a herder's step k dt + the base's braking v / (2 a); scripts/twin writes
# its own). Both collision guards' gains are capped at k / (e tau) per policy second: a barrier
# whose state is tau old, dh/dt = -gamma h(t - tau), approaches the kept distance without crossing
# it when gamma tau <= 1/e (the herders' 50 assumes the evaluator's tau = 0). 0: no delay (no cap).
loop_delay_s: 0.0
