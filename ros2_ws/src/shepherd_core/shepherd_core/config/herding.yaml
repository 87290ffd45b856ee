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
#     mid-episode starts with an empty map. Without xi it is contain (bit for bit).
# The default is search (experiments/idle_rule_default, held-out seeds 7000..): with unlimited
# sensing it is contain, which gathers sooner than follow (10H-100T C=3: -1.8% with the policy,
# -4.2% with the vortex heuristic, paired) and holds the gathered swarm (48 of 50 for 60 s, follow
# 0); with a sensing radius contain fails (xi = 5: 8 of 100 gathered) and search does not.
# Records made with follow pin --idle-behavior follow in their commands.
idle_behavior: search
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
fence_gap: 0.5            # a.u.; fence radius rho_G + 0.5 = 5.5 (10 herders: >= 2.3 a.u./s inward at the rim)
contain_radius: 8.0       # a.u. from the goal centre; = rho_G + fence_gap + lambda, the fence's reach (10 slowed t_g by 7.6% on seeds 0..49)
gate_clearance: 0.5       # a.u.; gate at lambda + 0.5 = 3 from the target
# search (used only with a sensing radius xi; follow_standoff and sweep_period as above):
search_stale: 120.0       # s: a cell this herder saw this long ago is stale again (one it never saw is stale from the start)
search_cell: 0.5          # cell side as a fraction of xi (a cell is seen when all of it is within xi: its
                          # centre within xi - cell/sqrt 2 = 0.65 xi); smaller = finer map, more cells to scan
search_margin: 15.0       # a.u.; the map covers rho_G + xi/2 <= r <= R + margin (targets pushed beyond R); the own
                          # sector is explored out to R + 2 xi only. Screened at xi = 2.5 (results/sensing_memory/
                          # screen.py, 42 seeds): margin 5 lost 6 episodes whose last target had gone to r = 33..40
search_distance_weight: 1.0   # s of staleness worth 1 s of travel at v_H
search_sector_weight: 1.0     # s per rad: a cell 1 rad from the herder's own bearing turns stale 1 s later than
                              # one on it (spreads the herders' later searches without messages; 0, 10, 120: slower).
                              # With search_box_speed, xi = 2.5: 3 -> 1 gives t_g 7199 -> 7066 steps on seeds 0..199,
                              # 7437 -> 7143 on held-out 1000..1199; xi = 5: 4427 -> 4449 (screen.py)
search_explore: 1.0       # 1: explore the own sector first (in either half of the cycle); 0: no (t_g +50% on the screen)
search_rim_rate: 1.0      # the age of the cells on the goal's rim (rho_G + xi/2 <= r < rho_G + 3 xi/2)
                          # counts this many times faster: targets diffuse out of the goal there
search_recall: 1.0        # 1: a target the herder sees beyond contain_radius marks its cell recalled (it was
                          # left there, e.g. while driving another): the herder's next search, in either half of
                          # its cycle, goes back to it first (xi = 2.5, seeds 0..199: t_g 9526 -> 8190 steps;
                          # docs/results.md, sensing with memory)
search_outward: 3.0       # a.u. of travel per a.u. of radius: the exploration ranks its sector's never-seen cells by
                          # distance - 3 x the cell's radius, so a herder explores the far end of its sector first
                          # (those targets take longest to bring in; it drives in what it meets on the way). xi = 2.5,
                          # seeds 0..199: t_g 8190 -> 7673 steps; held-out 1000..1199 8228 -> 7799 (screen.py;
                          # docs/results.md, sensing with memory); 0: the nearest never-seen cell first
search_box_speed: 1.0     # 1: a searching herder travels at the paper's per-axis limit (the larger velocity component
                          # at v_H: 8..11.3 a.u./s by direction, as the policy drives), 0: at |u| = v_H. xi = 2.5, seeds
                          # 0..199: t_g 7673 -> 7199 steps (screen.py; docs/results.md, sensing with memory)
# press (used only by idle_behavior: press):
press_gap: 1.25           # a.u. beyond the pressed target: lambda / 2, the SINCRO heuristic's delta (push beta (lambda - gap) = 3.75 a.u./s)
press_gain: 5.0           # 1/s, the SINCRO heuristic's alpha
# The collision guard: a safety layer on every herder's command, after the controller or idle rule
# and before the unicycle tracking (shepherd_core/guard.py, one call for the evaluator and the
# herder node; registered in shepherd_core/registry.py). Each herder decides from the poses it
# senses (within guard_range, and within xi where a sensing radius is set), with no messages.
#   none: the command as given (the paper's points: every record without bodies is made this way).
#   barrier: barrier certificates for single integrators (Wang, Ames & Egerstedt 2017, the
#     Robotarium's): for every sensed body j, h = |p - p_j|^2 - (r + r_j + guard_margin)^2 and
#     -2 (p - p_j) . u <= a gamma h - 2 (p - p_j) . v_j - 2 |p - p_j| guard_target_slack, a = 1/2
#     for another herder (each takes half: the decentralized split), 1 for a target (and for a
#     stopped herder), v_j a target's predicted drift (eq. 3's repulsion from the herders this
#     herder senses plus the obstacle force F_o(T), times guard_target_drift; 0 for herders); the
#     nearest command to the given
#     one under these half-planes and the box |u_x|, |u_y| <= v_H, solved exactly (2-D QP). Every
#     obstacle whose surface is within guard_range adds g . u >= -gamma h with h its signed
#     distance minus r_H + guard_margin and g its outward normal (a static surface).
#     shepherd.yaml's loop_delay_s caps gamma for a lab's delayed loop.
#     Unicycles: on the tracked point-offset point, radii grown by the offset (shepherd_core/guard.py).
#     With barrier the driving observation sees the bodies (guard_observe_bodies below).
#   auto: barrier where the bodies have radii (shepherd.yaml's herder_radius, target_radius), else none.
collision_guard: auto
guard_margin: 0.25        # a.u. kept beyond r_i + r_j: the targets' noise, sqrt(2 D dt) = 0.045 a.u. per step and
                          # axis, is 5.6 sigma from contact (0.2 with gamma 20: noise contacts in 7 of 50 episodes)
guard_gain: 50.0          # 1/s, gamma in (0, 100]; gamma dt <= 1 keeps the certificate step for step; gamma dt = 0.5
                          # undoes half a noise kick per step (5H-10T r = 0.3, 50 seeds: 20, 50, 100 gave t_g 1.09x,
                          # 1.08x, 1.09x points with the shifted observation below)
guard_range: 3.0          # a.u.: bodies whose centre is farther are ignored (the barrier binds within ~ speed / gamma of D)
guard_target_drift: 1.0   # 0..1: the fraction of a target's predicted drift (away from the herders pushing it) credited
                          # (scripts/twin: 0.5, its robot bases reach a command only after v / a)
guard_target_slack: 0.0   # a.u./s: allowance for a target's unmodelled speed toward the herder (contact repulsion)
guard_observe_bodies: 1.0 # the driving observation moves the herder's target toward it by this x (r_H + r_T + margin)
                          # (never past the herder): the policy, trained on points, sees the gap to the barrier as the
                          # distance, closes in and pushes as on points. 0: the true position (5H-10T r = 0.3, 50 seeds:
                          # t_g 1.85x points, targets pushed outward while the herder works round a body it cannot pass
                          # through); 1: 1.08x (experiments/collision_guard)
