# shepherd: every physical and scenario parameter, in one place.
# Units are the paper's arbitrary units (a.u.) for length and seconds of simulated time.
# Values marked "Table I" are the paper's (Punzo et al., Table I); the rest are our choices
# where the paper is silent, each with its reason. The loader (shepherd_sim/params.py)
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
# Training curriculum: probability that the target starts in the cone Omega_0* behind the
# obstacle (Sec. IV.A). The cone's apex is the goal centre and its half-angle is the
# obstacle's angular half-width seen from there, atan((L/2)/|P|) times cone_scale: the
# region the obstacle shadows from the goal.
p_obs: 0.5
cone_scale: 1.0

# --- Episode limits ----------------------------------------------------------
# 1H-1T training/validation episodes: 2000 steps (20 s). The paper's 1.2e8 steps over 1e5
# episodes is an *average* of 1200 steps per episode; with episodes ending on success, the
# limit must lie above it. At 1200 the paper's own baseline, the vortex herder, solves only
# 88.4% of our 1000 validation episodes (targets far behind an obstacle need ~15 s); its
# success saturates by 2000 (98.4%; 98.6% at 3000; results/1h1t_3000/summary.md).
episode_steps_1h1t: 2000
# Multi-agent episodes: the paper reports t_g = 9.49e3 +- 3.38e3 steps for 10H-100T, so
# the limit must sit well above mean + 3 std.
episode_steps_multi: 30000

# --- Reward (Table II) -----------------------------------------------------
k_a: 0.05   # herder-target distance penalty (while the target is outside the goal)
k_s: 0.1    # target-goal distance penalty (while the target is outside the goal)
k_c: 0.02   # control effort penalty
# The effort term is k_c |u| / effort_scale. With effort_scale = v_H it penalises the command
# in units of v_H (the policy's own action range, |u|/v_H <= sqrt 2). With effort_scale = 1
# (|u| in a.u./s) the effort of driving at full speed, k_c v_H sqrt 2 = 0.23 per step, equals
# what pushing a target at ~4 a.u./s saves over the gamma = 0.98 horizon
# (k_s * 0.04 / (1 - gamma) = 0.2 per step): PPO then learns to wait beside the target, and our
# run with that reading plateaued at ~25% success (runs/ppo_rel, see results/1h1t/).
effort_scale: 8.0
