# shepherd: the herders' rule for the SINCRO group's open-field setting (config/sincro_open_field.yaml:
# D = 1, dt = 0.05, walls at +-25), used by its herdability map (results/open_field/run.sh map_walls).
# It is config/herding.yaml with the press idle rule (idle herders keep pushing the outermost target
# of their own cell inside the goal; the SINCRO heuristic's gap lambda/2 and gain 5) and contain's
# fence retuned to their tenfold noise: fence_gap 0.25 and contain_radius 10 (chosen with contain
# before press existed, on an ad-hoc screen of seeds 0..7, the policy: N = 8, M = 49: 8/8 episodes
# gathered, against 5/8 with herding.yaml's 0.5 and 8). press against contain: an ad-hoc screen (not
# kept) with an earlier, 1.2e7-step policy trained in this setting, walls, seeds 0..3: N = 5, M = 49:
# 4/4 reach chi = 1 against 2/4 (mean peak chi 1.0 against 0.990); N = 7, M = 100: 3/4 against 1/4.
# press_gap 0.75 and 1.75 did no better at N = 2, M = 16 (a 2e7-step model: mean peak chi 0.89, 0.95 against 0.95).
# Everything else is herding.yaml's.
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
#   press: contain, for strong noise (the SINCRO group's D = 1; config/sincro_herding.yaml): an idle
#     herder whose own nearest-herder cell holds visible targets (all inside the goal, or it would
#     have an admissible one) goes press_gap beyond the one farthest from the goal centre, on its
#     bearing (gain press_gain, saturated at v_H), and pushes it toward the centre: the SINCRO
#     group's heuristic herder on the targets the paper's rule leaves alone. With an empty cell,
#     contain. Measured in the SINCRO setting only (results/open_field, docs/results.md).
#   search: contain, and with a sensing radius xi a search for what it cannot see: an idle herder
#     that sees a target outside the goal beyond contain_radius follows it (follow); one that sees
#     none (or only some near the goal, which their drivers bring in) first explores its own sector
#     (bearings within pi/N of its fence slot 2 pi j/N, out to R + 2 xi): it goes to the nearest
#     cell there of its own coverage map (docs/core.md, "search with memory";
#     shepherd_core/search_memory.py: the time it last saw each cell whole) that it has never
#     seen; then, in the outer half of its sweep cycle only, to a stale cell: one never seen, or
#     unseen for search_stale s, plus search_sector_weight s per rad from its own bearing
#     2 pi frac(j * golden ratio), the one with the least -age + search_distance_weight * travel
#     time; in the inner half, or with no stale cell, it fences as contain does (without the fence
#     the gathered targets leak out within seconds). No map is shared; a herder process restarted
#     mid-episode starts with an empty map. Without xi it is contain. Not the default: follow keeps
#     every committed record (results/sensing_memory).
idle_behavior: press
follow_standoff: 3.0      # a.u.; above lambda = 2.5
sweep_period: 20.0        # s
# contain: hold the swarm once gathered (docs/hold.md; shepherd_core/kernels/contain.py has the
#   physics). An idle herder that sees a target outside the goal farther than contain_radius
#   from its centre, or with a sensing radius nothing at all, does what follow does (so
#   gathering away from the goal is follow's); otherwise it fences: it parks at its own slot,
#   angle 2 pi j / N, on the circle of radius rho_G + fence_gap, inside rho_G + lambda so that
#   its repulsion reaches over the rim and pushes diffusing targets back in (a passive ring
#   beyond rho_G + lambda cannot: a lone target leaves the goal after ~31 s on average). A
#   target beyond the fence (which the fence would push outward) opens a gate: the herders whose
#   slots are within lambda + gate_clearance of it move along the circle to that distance, and
#   its driver brings it in.
fence_gap: 0.25           # a.u.; fence radius rho_G + 0.25 (herding.yaml: 0.5): deeper reach at the rim against D = 1
contain_radius: 10.0      # a.u. (herding.yaml: 8): herders follow until the targets are within 10 of the centre
gate_clearance: 0.5       # a.u.; gate at lambda + 0.5 = 3 from the target
# search (used only with a sensing radius xi; follow_standoff and sweep_period as above):
search_stale: 120.0       # s: a cell this herder saw this long ago is stale again (one it never saw is stale from the start)
search_cell: 0.5          # cell side as a fraction of xi (a cell is seen when all of it is within xi: its
                          # centre within xi - cell/sqrt 2 = 0.65 xi); smaller = finer map, more cells to scan
search_margin: 15.0       # a.u.; the map covers rho_G + xi/2 <= r <= R + margin (targets pushed beyond R); the own
                          # sector is explored out to R + 2 xi only. Screened at xi = 2.5 (results/sensing_memory/
                          # screen.py, 42 seeds): margin 5 lost 6 episodes whose last target had gone to r = 33..40
search_distance_weight: 1.0   # s of staleness worth 1 s of travel at v_H
search_sector_weight: 3.0     # s per rad: a cell 1 rad from the herder's own bearing turns stale 3 s later than
                              # one on it (spreads the herders' later searches without messages; 0, 10, 120: slower)
search_explore: 1.0       # 1: explore the own sector first (in either half of the cycle); 0: no (t_g +50% on the screen)
search_rim_rate: 1.0      # the age of the cells on the goal's rim (rho_G + xi/2 <= r < rho_G + 3 xi/2)
                          # counts this many times faster: targets diffuse out of the goal there
search_recall: 1.0        # 1: a target the herder sees beyond contain_radius marks its cell recalled (it was
                          # left there, e.g. while driving another): its next search goes back to it first
search_outward: 3.0       # the exploration ranks never-seen cells by distance - 3 x their radius (far end first)
search_box_speed: 1.0     # travel at the per-axis limit (herding.yaml)
# press (used only by idle_behavior: press):
press_gap: 1.25           # a.u. beyond the pressed target: lambda / 2, the SINCRO heuristic's delta (push beta (lambda - gap) = 3.75 a.u./s)
press_gain: 5.0           # 1/s, the SINCRO heuristic's alpha
