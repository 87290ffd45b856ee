# The multi-agent env (shepherd_core.marl, docs/marl.md): what each herder observes and the rewards.
# The physics is shepherd.yaml's, the idle rule of the baseline herding.yaml's.

# observation: the k nearest targets and herders each herder senses (within xi), padded with a mask
observed_targets: 8       # k_T
observed_herders: 4       # k_H (other herders)
observation_bound: 10.0   # |entries| are clipped to this (positions are in units of R, the domain radius)

# team reward per step: chi_gain (chi(t + dt) - chi(t)) - time_penalty dt + goal_bonus [the step chi* is reached]
chi_gain: 10.0
time_penalty: 1.0         # 1/s
goal_bonus: 10.0
# per-agent terms added to each herder's reward (eq. 9's, on its own target T*_n; 0 for a herder without a
# target or lost): - approach_gain |T*_n - H_n| / R - goal_gain max(|T*_n| - rho_G, 0) / R; 0 and 0 give
# every herder the team reward alone
approach_gain: 0.0
goal_gain: 0.0

# step cap (truncation); 0: shepherd.yaml's episode_steps_multi
max_steps: 0
