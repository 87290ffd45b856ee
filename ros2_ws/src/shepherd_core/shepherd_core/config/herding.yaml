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
#   search: follow, except with nothing visible (only with a sensing radius xi): each herder
#     keeps its own coverage map (docs/core.md, "search with memory"; shepherd_core/search_memory.py),
#     the time it last saw each cell whole. It sweeps as follow does until a cell turns stale
#     (unseen for search_stale s plus search_sector_weight s per rad from its own bearing
#     2 pi frac(j * golden ratio)); then, in the outer half of its sweep cycle only (the inner half
#     keeps sweeping the goal's rim, where gathered targets leak out), it goes to the stale cell with
#     the least -age + search_distance_weight * travel time. No map is shared; a herder process
#     restarted mid-episode starts with an empty map. Same records as follow without xi.
#     Not the default: at xi = 2.5 it gathers 89.0% against follow's 84.5% (seeds 0..199) with about
#     the same t_g (results/sensing_memory), short of issue 24's targets; follow keeps every record.
idle_behavior: follow
follow_standoff: 3.0      # a.u.; above lambda = 2.5
sweep_period: 20.0        # s
# search (used only with a sensing radius xi; follow_standoff and sweep_period as above):
search_stale: 120.0       # s: a cell unseen this long (by this herder) is searched; until then the herder sweeps
search_cell: 0.5          # cell side as a fraction of xi (a cell is seen when all of it is within xi: its
                          # centre within xi - cell/sqrt 2 = 0.65 xi); smaller = finer map, more cells to scan
search_margin: 5.0        # a.u.; the map covers rho_G + xi/2 <= r <= R + margin (targets pushed beyond R)
search_distance_weight: 1.0   # s of staleness worth 1 s of travel at v_H
search_sector_weight: 120.0   # s per rad: a cell 1 rad from the herder's own bearing turns stale 120 s later
                              # than one on it; splits the search between herders without messages
search_rim_rate: 1.0      # the age of the cells on the goal's rim (rho_G + xi/2 <= r < rho_G + 3 xi/2)
                          # counts this many times faster: targets diffuse out of the goal there
