# shepherd: the settings of the 1H-1T driving task that only training and 1H-1T validation
# use: curriculum, episode limit and reward (Sec. IV.A, eq. 9, Table II). The physics is in
# shepherd.yaml next to this file. The same loader (shepherd_core/params.py) rejects unknown
# keys, wrong types and out-of-range values.

# --- Curriculum ------------------------------------------------------------
# Probability that the target starts in the cone Omega_0* behind the obstacle (Sec. IV.A).
# The cone's apex is the goal centre and its half-angle is the obstacle's angular half-width
# seen from there, atan((L/2)/|P|) times cone_scale: the region the obstacle shadows from the
# goal.
p_obs: 0.5
cone_scale: 1.0
# p_obs of the trainer's polish phase (the low-noise phase after the main run, ppo.py POLISH):
# the main phase's remaining failures mostly start in the cone, so the phase sees more of them.
# Polishing the main run's last snapshot with 0.5 / 0.7 / 0.9: 4988 / 4996 / 4993 of 5000
# selection episodes, 4975 / 4984 / 4980 within 1200 steps (experiments/training/polish.md).
polish_p_obs: 0.7
# Probability that an episode with its target in the cone starts with the herder 0.2-2 a.u. off
# the obstacle's goal-side face, within +-0.3 L of its middle (scenario.sample_face_start): the
# state where a deterministic actor that goes round by the nearer side can stall, held by the
# obstacle's repulsion (docs/training.md, the polish phase). None in the main phase
# (exploration noise leaves that state); the polish phase trains on it.
p_face: 0.0
polish_p_face: 0.3

# --- Episode limit -----------------------------------------------------------
# 1H-1T training/validation episodes: 2000 steps (20 s). The paper's 1.2e8 steps over 1e5
# episodes is an *average* of 1200 steps per episode; with episodes ending on success, the
# limit must lie above it: at 1200 the paper's own baseline, the vortex herder, misses many
# episodes whose target starts far behind an obstacle, and its success saturates by 2000
# (success by limit: results/1h1t/summary.md, results/1h1t_3000/summary.md).
episode_steps_1h1t: 2000

# --- Reward (Table II) -----------------------------------------------------
k_a: 0.05   # herder-target distance penalty (while the target is outside the goal)
k_s: 0.1    # target-goal distance penalty (while the target is outside the goal)
k_c: 0.02   # control effort penalty
# The effort term is k_c |u| / effort_scale. With effort_scale = v_H it penalises the command
# in units of v_H (the policy's own action range, |u|/v_H <= sqrt 2). With effort_scale = 1
# (|u| in a.u./s) the effort of driving at full speed, k_c v_H sqrt 2 = 0.23 per step, equals
# what pushing a target at ~4 a.u./s saves over the gamma = 0.98 horizon
# (k_s * 0.04 / (1 - gamma) = 0.2 per step): PPO then learns to wait beside the target instead
# of pushing it (docs/training.md, "departures from Table II").
effort_scale: 8.0

# --- Several targets (1H-kT) -------------------------------------------------
# The paper trains on one target (1H-1T). With targets > 1 the herder drives the farthest of
# them outside the goal (the paper's selection, eq. 10, with one herder: every target is its
# own), the reward of eq. 9 is taken on that target, and the episode ends when all are in the
# goal. The first target follows the curriculum above; the others are uniform in the disc of
# cluster_radius a.u. around it (within Omega_0), about the cell a herder of 10H-100T owns.
# A training that sees target switching (experiments/unicycle/README.md). 1: the paper's task.
targets: 1
cluster_radius: 8.0   # a.u.

# --- The N-herder task (fleet training) ----------------------------------------
# fleet_herders > 0 trains in the task itself: fleet_herders herders, fleet_targets targets and
# fleet_obstacles obstacles sampled as in Sec. VI, every herder a row of the shared policy, the
# paper's selection and the idle rule of herding.yaml, episodes of at most episode_steps_fleet
# steps. The trainer's num_envs must be a multiple of fleet_herders. fleet_reward: eq. 9's goal
# term on the target the herder drives (own) or the mean over all targets, shared by the team
# (team) (shepherd_core/fleet_env.py).
# 0: the driving task above (the paper's training).
fleet_herders: 0
fleet_targets: 100
fleet_obstacles: 3
episode_steps_fleet: 12000   # 120 s: twice the unicycles' mean t_g in 10H-100T C=3
fleet_reward: own
