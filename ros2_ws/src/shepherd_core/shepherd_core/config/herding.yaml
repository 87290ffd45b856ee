# shepherd: the herders' decision rule beyond the paper's target selection (herder node and
# evaluator; the world node does not read it). Loaded by shepherd_core/params.py like the others.

# What a herder without an admissible target does (Sec. IV.B leaves it to "wait on the goal
# boundary"); the idle rules are registered in shepherd_core/registry.py. The two compared on
# the same seeds: results/robust.md (idle rule), results/multi/scaling.md, docs/results.md.
#   goal_rim: the paper's rule: move to the nearest point of the goal circle and wait there.
#     With many herders the waiting herders line the rim closer than lambda and repel the last
#     targets outward; with a sensing radius they never see targets beyond rho_G + xi.
#   follow: wait behind the nearest visible target outside the goal, at follow_standoff
#     (> lambda, so the waiting herder does not push it) on the side away from the goal, out of
#     its path; each herder offsets its point by its own index (bearing within +-45 deg,
#     distance +0..25%) so that followers never coincide or tie (the selection needs a strictly
#     closest herder). With nothing visible (only possible with a sensing radius), sweep: orbit
#     the goal counter-clockwise at v_H while the orbit radius breathes between rho_G + xi/2 and
#     R + xi with period sweep_period, each herder at its own phase.
idle_behavior: follow
follow_standoff: 3.0      # a.u.; above lambda = 2.5
sweep_period: 20.0        # s
