# The release records under results/: every file here is listed below with the committed command
# that regenerates it and what it backs. `scripts/reproduce_results` runs these commands (in this
# order; `--list` shows them, `--only ID` runs some); `scripts/check_results` (in CI) checks that
# every tracked file under results/ is listed, every listed file exists, every entry is cited by the
# README or docs/, and the size budget. `files` are paths relative to the repository root; a `*`
# or `**` pattern matches the files of a study's cells.
# kind: record (an evaluation: the same bits on any x86-64 CPU), figure (made from records),
# benchmark (timings: this CPU's, never the same twice) or training (a training run's logs: a
# rerun on another CPU differs in its last bits). reproduce_results runs record and figure
# entries by default; `--kind benchmark` or `--kind training` run the others.

- id: validation_1h1t
  kind: record
  command: scripts/validate_1h1t validate --episodes 1000 --run-dir results/training/recipe2 --out results/1h1t --update-sidecar --no-progress
  files:
    - results/1h1t/episodes.json.gz
    - results/1h1t/summary.md
    - results/1h1t/fig2_training.png
    - results/1h1t/fig3ab_metrics.png
    - results/1h1t/fig3cd_trajectories.png
  backs: README headline 1H-1T; docs/results.md 1H-1T validation; docs/models.md

- id: validation_1h1t_3000
  kind: record
  command: scripts/validate_1h1t validate --episodes 1000 --max-steps 3000 --out results/1h1t_3000 --no-figures --no-progress
  files: [results/1h1t_3000/episodes.json.gz, results/1h1t_3000/summary.md]
  backs: docs/results.md 1H-1T validation (success at 3000 steps)

- id: validation_1h1t_heldout
  kind: record
  command: scripts/validate_1h1t validate --episodes 3000 --base-seed 2000000 --out results/1h1t_heldout --no-figures --no-progress
  files: [results/1h1t_heldout/episodes.json.gz, results/1h1t_heldout/summary.md]
  backs: README headline 1H-1T held-out; docs/models.md

- id: failures_1h1t
  kind: record
  command: python -m shepherd_core.studies.failures --model models/driving_policy.pt --from results/1h1t/episodes.json > results/1h1t/failures.json
  files: [results/1h1t/failures.json]
  backs: docs/results.md 1H-1T validation; docs/training.md

- id: multi_paper_policy
  kind: record
  command: scripts/evaluate --herders 10 --targets 100 --obstacles 3 --episodes 1000 --seed 0 --controller policy --idle-behavior goal_rim --workers 2 --no-progress --out results/multi/paper_10h100t_ppo && python -m shepherd_core.evaluation.pack gzip results/multi/paper_10h100t_ppo
  files: [results/multi/paper_10h100t_ppo/results.json.gz, results/multi/paper_10h100t_ppo/summary.md]
  backs: README headline 10H-100T; docs/results.md 10H-100T

- id: multi_paper_vortex
  kind: record
  command: scripts/evaluate --herders 10 --targets 100 --obstacles 3 --episodes 1000 --seed 0 --controller vortex --idle-behavior goal_rim --workers 2 --no-progress --out results/multi/paper_10h100t_vortex && python -m shepherd_core.evaluation.pack gzip results/multi/paper_10h100t_vortex
  files: [results/multi/paper_10h100t_vortex/results.json.gz, results/multi/paper_10h100t_vortex/summary.md]
  backs: README headline 10H-100T; docs/results.md 10H-100T

- id: multi_default_policy
  kind: record
  command: scripts/evaluate --herders 10 --targets 100 --obstacles 3 --episodes 1000 --seed 0 --controller policy --workers 2 --no-progress --out results/multi/10h100t_search_ppo && python -m shepherd_core.evaluation.pack gzip results/multi/10h100t_search_ppo
  files: [results/multi/10h100t_search_ppo/results.json.gz, results/multi/10h100t_search_ppo/summary.md]
  backs: README headline (the default idle rule); docs/results.md idle rules

- id: multi_default_vortex
  kind: record
  command: scripts/evaluate --herders 10 --targets 100 --obstacles 3 --episodes 1000 --seed 0 --controller vortex --workers 2 --no-progress --out results/multi/10h100t_search_vortex && python -m shepherd_core.evaluation.pack gzip results/multi/10h100t_search_vortex
  files: [results/multi/10h100t_search_vortex/results.json.gz, results/multi/10h100t_search_vortex/summary.md]
  backs: README headline (the default idle rule); docs/results.md idle rules

- id: fig4
  kind: figure
  command: scripts/plot_episode --representative results/multi/paper_10h100t_ppo/results.json --controller policy --out results/multi/fig4_episode.png
  files: [results/multi/fig4_episode.png, results/multi/fig4_episode.json]
  backs: docs/results.md 10H-100T (Fig. 4)

- id: animation
  kind: figure
  command: scripts/plot_episode --herders 10 --targets 100 --obstacles 3 --seed 0 --animate --size 400 --max-frames 100 --gif-colors 32 --out results/animation/10h100t_c3_seed0.png
  files:
    - results/animation/10h100t_c3_seed0.gif
    - results/animation/10h100t_c3_seed0.mp4
    - results/animation/10h100t_c3_seed0.png
    - results/animation/10h100t_c3_seed0.json
  backs: README front page animation; docs/running.md animations

- id: agreement
  kind: record
  command: python -m shepherd_bringup.agreement --episodes 20 --out results/agreement
  files:
    - results/agreement/agreement.json
    - results/agreement/agreement.md
    - results/agreement/batch/results.json
    - results/agreement/ros/metrics.jsonl
    - results/agreement/ros/run.json
  backs: README headline agreement; docs/results.md ROS agrees with the evaluator

- id: agreement_unicycle
  kind: record
  command: python -m shepherd_bringup.agreement --herders 10 --targets 100 --obstacles 3 --episodes 3 --herder-model unicycle --idle-behavior follow --out results/agreement_unicycle
  files:
    - results/agreement_unicycle/agreement.json
    - results/agreement_unicycle/agreement.md
    - results/agreement_unicycle/batch/results.json
    - results/agreement_unicycle/ros/metrics.jsonl
    - results/agreement_unicycle/ros/params.yaml
    - results/agreement_unicycle/ros/run.json
  backs: docs/real-robots.md

- id: scaling
  kind: record
  command: scripts/scaling_study --cells 5x50:16,10x100:16,20x200:8,50x500:4 --obstacle-counts 1,3,5 --controller policy --idle-behavior goal_rim --workers 2 --chunk 2 --out results/multi --no-progress --force && python -m shepherd_core.evaluation.pack gzip results/multi/scaling
  files:
    - results/multi/scaling.json
    - results/multi/scaling.md
    - results/multi/scaling_success.png
    - results/multi/scaling_tg.png
    - results/multi/scaling/*/results.json.gz
  backs: docs/results.md scaling

- id: stall
  kind: record
  command: >-
    python -m shepherd_core.studies.stall --herders 20 --targets 200 --obstacles 1 --seed 0 --idle-behavior goal_rim > results/multi/stall_20h200t_c1_seed0.json &&
    python -m shepherd_core.studies.stall --herders 10 --targets 100 --obstacles 3 --seed 0 --idle-behavior goal_rim > results/multi/stall_10h100t_c3_seed0.json &&
    python -m shepherd_core.studies.stall --herders 50 --targets 500 --obstacles 1 --seed 0 --idle-behavior goal_rim --steps 12000 --last 20 > results/multi/stall_50h500t_c1_seed0.json
  files: [results/multi/stall_20h200t_c1_seed0.json, results/multi/stall_10h100t_c3_seed0.json, results/multi/stall_50h500t_c1_seed0.json]
  backs: docs/results.md stall diagnostics

- id: sensing
  kind: record
  command: scripts/sensing_study --episodes 8 --radii 2.5,5,10,20,inf --controller both --idle-behavior goal_rim --workers 2 --chunk 4 --out results/multi --no-progress --force && python -m shepherd_core.evaluation.pack gzip results/multi/sensing
  files:
    - results/multi/sensing.json
    - results/multi/sensing.md
    - results/multi/sensing.png
    - results/multi/sensing/*/results.json.gz
  backs: docs/results.md limited sensing

- id: robust_policy
  kind: record
  command: scripts/robust_study --controller policy --idle-behavior follow --out results --no-progress --force && python -m shepherd_core.evaluation.pack gzip results/robust
  files:
    - results/robust.json
    - results/robust.md
    - results/robust_loss.png
    - results/robust_scale.png
    - results/robust_sensing.png
    - results/robust/**/results.json.gz
  backs: README headline robust rows; docs/results.md robust herding and idle rule

- id: robust_vortex
  kind: record
  command: scripts/robust_study --controller vortex --idle-behavior follow --out results/vortex --no-progress --force && python -m shepherd_core.evaluation.pack gzip results/vortex
  files:
    - results/vortex/robust.json
    - results/vortex/robust.md
    - results/vortex/robust_loss.png
    - results/vortex/robust_scale.png
    - results/vortex/robust_sensing.png
    - results/vortex/robust/**/results.json.gz
  backs: README headline robust rows; docs/results.md robust herding and idle rule

- id: hold
  kind: record
  command: scripts/studies/hold
  files:
    - results/hold/10h100t_contain/pieces.json.gz
    - results/hold/10h100t_follow/pieces.json.gz
    - results/hold/20h200t_contain/pieces.json.gz
    - results/hold/50h500t_contain/pieces.json.gz
    - results/hold/hold.md
    - results/hold/hold.json
    - results/hold/hold_quality.png
  backs: README gathered and held; docs/hold.md; docs/results.md gathering and holding

- id: hold_figures
  kind: figure
  command: scripts/studies/hold_figures
  files:
    - results/hold/fig4_follow_seed0.png
    - results/hold/fig4_follow_seed0.json
    - results/hold/fig4_contain_seed0.png
    - results/hold/fig4_contain_seed0.json
    - results/hold/fig4_contain_seed0.gif
    - results/hold/fig4_contain_seed0.mp4
  backs: docs/hold.md; docs/results.md gathering and holding

- id: sensing_memory
  kind: record
  command: scripts/studies/sensing_memory
  files: [results/sensing_memory/pieces.json.gz, results/sensing_memory/summary.md, results/sensing_memory/sensing_memory.png]
  backs: README headline search row; docs/results.md limited sensing with memory

- id: open_field
  kind: record
  command: scripts/studies/open_field evaluate summary
  files:
    - results/open_field/2h5t_c0/results.json
    - results/open_field/2h5t_c0/summary.md
    - results/open_field/5h50t_c0/pieces.json.gz
    - results/open_field/10h100t_c0/pieces.json.gz
    - results/open_field/summary.md
  backs: README headline open field; docs/results.md open fields

- id: herdability
  kind: record
  command: scripts/studies/open_field map_ours map_walls map_walls_paper_model heldout_walls plot
  files:
    - results/open_field/ours/herdability_policy.json
    - results/open_field/ours/herdability_vortex.json
    - results/open_field/sincro_walls/herdability_policy.json
    - results/open_field/sincro_walls/herdability_vortex.json
    - results/open_field/sincro_walls_paper_model/herdability_policy.json
    - results/open_field/sincro_walls_heldout/*/herdability_policy.json
    - results/open_field/herdability_ours.md
    - results/open_field/herdability_ours.png
    - results/open_field/herdability_sincro_walls.md
    - results/open_field/herdability_sincro_walls.png
    - results/open_field/herdability_sincro_walls_paper_model.md
    - results/open_field/herdability_sincro_walls_paper_model.png
  backs: README headline herdability; docs/results.md open fields

- id: validation_sincro_model
  kind: record
  command: scripts/validate_1h1t validate --params config/sincro_open_field.yaml --model models/driving_policy_sincro.pt --episodes 1000 --run-dir results/open_field/sincro_model/training --out results/open_field/sincro_model/1h1t --update-sidecar --no-progress && python -m shepherd_core.evaluation.pack gzip results/open_field/sincro_model/1h1t
  files:
    - results/open_field/sincro_model/1h1t/episodes.json.gz
    - results/open_field/sincro_model/1h1t/summary.md
    - results/open_field/sincro_model/1h1t/fig2_training.png
    - results/open_field/sincro_model/1h1t/fig3ab_metrics.png
    - results/open_field/sincro_model/1h1t/fig3cd_trajectories.png
  backs: docs/models.md (the SINCRO-setting policy)

- id: mocap_realtime
  kind: benchmark
  command: scripts/studies/mocap_realtime
  files:
    - results/mocap_realtime/evaluator_holonomic/results.json.gz
    - results/mocap_realtime/evaluator_unicycle/results.json.gz
    - results/mocap_realtime/holonomic.json
    - results/mocap_realtime/holonomic.md
    - results/mocap_realtime/unicycle.json
    - results/mocap_realtime/unicycle.md
  backs: docs/real-robots.md

- id: bench_core
  kind: benchmark
  command: nice -n 10 python bench/core_steps.py --repeats 7 --seconds 0.5
  files: [results/core_benchmark.md, results/core_benchmark.json]
  backs: docs/results.md benchmarks; docs/core.md

- id: bench_policy_kernel
  kind: benchmark
  command: nice -n 10 python bench/policy_kernel_ab.py --repeats 7 --seconds 0.5
  files: [results/policy_kernel_ab.md, results/policy_kernel_ab.json]
  backs: docs/results.md benchmarks

- id: bench_policy_inference
  kind: benchmark
  command: nice -n 10 python bench/policy_inference.py
  files: [results/policy_inference.md, results/policy_inference.json]
  backs: docs/results.md benchmarks

- id: bench_compile_cost
  kind: benchmark
  command: python bench/compile_cost.py OLD_TREE --rounds 3
  files: [results/compile_cost.md, results/compile_cost.json]
  backs: docs/results.md benchmarks; docs/core.md

- id: bench_fleet_speed
  kind: benchmark
  command: bash bench/fleet_speed.sh
  files:
    - results/fleet_speed.md
    - results/fleet_speed/old.json
    - results/fleet_speed/new.json
    - results/step_breakdown.md
    - results/step_breakdown.json
    - results/agreement_100h/agreement.json
    - results/agreement_100h/agreement.md
    - results/agreement_100h/batch/results.json
    - results/agreement_100h/ros/metrics.jsonl
    - results/agreement_100h/ros/run.json
  backs: README headline ROS speed; docs/results.md benchmarks; docs/fleets-and-faults.md

- id: bench_ros_lockstep
  kind: benchmark
  command: nice -n 10 python bench/ros_lockstep.py --episodes 3 --steps 300
  files: [results/ros_benchmark.md, results/ros_benchmark.json]
  backs: docs/results.md benchmarks

- id: bench_dds_publish
  kind: benchmark
  command: nice -n 10 python bench/dds_publish.py --count 3000
  files: [results/dds_publish.md, results/dds_publish.json]
  backs: docs/results.md benchmarks

- id: bench_bag_writer
  kind: benchmark
  command: nice -n 10 python bench/bag_writer.py
  files: [results/bag_writer.json]
  backs: docs/results.md benchmarks

- id: bench_recorder_executor
  kind: benchmark
  command: nice -n 10 python bench/recorder_executor.py
  files: [results/recorder_executor.json]
  backs: docs/results.md benchmarks

- id: bench_training_throughput
  kind: benchmark
  command: nice -n 10 python bench/training_throughput.py --updates 2 --repeats 3
  files: [results/training_throughput.md, results/training_throughput.json]
  backs: docs/results.md benchmarks; docs/training.md

- id: bench_training_breakdown
  kind: benchmark
  command: nice -n 10 python bench/training_breakdown.py --repeats 5 --snapshot-repeats 3 --out results/training_breakdown
  files: [results/training_breakdown.md, results/training_breakdown.json]
  backs: docs/results.md benchmarks

- id: bench_evaluator_throughput
  kind: benchmark
  command: >-
    git worktree add /tmp/old_9b3f18b 9b3f18b &&
    nice -n 5 python bench/evaluator_throughput.py --old-tree /tmp/old_9b3f18b --rounds 3 --out results/evaluator_throughput &&
    nice -n 5 python bench/evaluator_throughput.py --old-tree /tmp/old_9b3f18b --rounds 3 --herders 100 --targets 1000 --episodes 20 --out results/evaluator_throughput_100h
  files:
    - results/evaluator_throughput.md
    - results/evaluator_throughput.json
    - results/evaluator_throughput_100h.md
    - results/evaluator_throughput_100h.json
  backs: docs/results.md benchmarks

- id: bench_training_rollout
  kind: benchmark
  command: nice -n 19 python bench/training_rollout_ab.py --updates 4 --rounds 4 --out results/training_rollout_ab
  files: [results/training_rollout_ab.md, results/training_rollout_ab.json]
  backs: docs/results.md benchmarks; docs/training.md

- id: bench_evaluator_breakdown
  kind: benchmark
  command: nice -n 10 python bench/evaluator_breakdown.py --repeats 5 --steps 300 --e2e --out results/evaluator_breakdown
  files: [results/evaluator_breakdown.md, results/evaluator_breakdown.json]
  backs: docs/results.md benchmarks

- id: lab_study
  kind: record
  command: scripts/studies/lab time_scale unicycle bodies robots diffusion
  files:
    - results/lab/time_scale_k3.json
    - results/lab/diffusion_k*.json
    - results/lab/*/results.json.gz
    - results/lab/*/summary.md
  backs: docs/real-robots.md (bodies, the collision guard and robot targets; the time scale)

- id: twin_study
  kind: record
  command: scripts/studies/twin omni drills burger evaluator
  files:
    - results/twin/episodes.jsonl
    - results/twin/eval_*/results.json.gz
  backs: "docs/lab.md: the twin's measured runs (omni robots at three latencies, Burger-like unicycles, the drills)"

- id: training_recipe2
  kind: training
  command: scripts/train --run-dir results/training/recipe2 --no-progress
  files:
    - results/training/recipe2/config.json
    - results/training/recipe2/progress.csv
    - results/training/recipe2/episodes.csv
    - results/training/recipe2/polish/config.json
    - results/training/recipe2/polish/progress.csv
    - results/training/recipe2/polish/episodes.csv
  backs: docs/training.md; docs/models.md (the committed policy's training logs)

- id: training_sincro_model
  kind: training
  command: scripts/train --preset fast --seed 3 --total-steps 40000000 --params config/sincro_open_field.yaml --run-dir results/open_field/sincro_model/training --no-progress
  files: [results/open_field/sincro_model/training/config.json, results/open_field/sincro_model/training/progress.csv]
  backs: docs/models.md (the SINCRO-setting policy)

- id: training_fast_preset
  kind: training
  command: >-
    quick() { nice -n 10 scripts/train --preset quick --seed $1 --run-dir results/training/quick_s$1 --no-progress &&
    nice -n 10 scripts/validate_1h1t time-to-99 --run-dir results/training/quick_s$1 --episodes 200 --every 1 --stop-at-first --out results/training/quick_s$1 --no-progress; } &&
    fast() { nice -n 10 scripts/train --preset fast --seed 3 --total-steps 7000000 --run-dir results/training/fast_amd_s3 --no-progress &&
    nice -n 10 scripts/validate_1h1t time-to-99 --run-dir results/training/fast_amd_s3 --episodes 200 --every 2 --stop-at-first --out results/training/fast_amd_s3 --no-progress; } &&
    quick 1 && quick 2 && quick 3 && fast
  files:
    - results/training/quick_s*/config.json
    - results/training/quick_s*/progress.csv
    - results/training/quick_s*/time_to_99.json
    - results/training/fast_amd_s3/config.json
    - results/training/fast_amd_s3/progress.csv
    - results/training/fast_amd_s3/time_to_99.json
  backs: docs/training.md (the fast and quick presets)

- id: bench_marl
  kind: benchmark
  command: >-
    nice -n 5 python bench/marl_throughput.py --out results/marl.json &&
    nice -n 5 python -m shepherd_core.marl.ippo --out results/marl.json
  files: [results/marl.json]
  backs: docs/marl.md (throughput of herding_v0; the rule as a PettingZoo policy against the evaluator; the example learner's curve against the rule)
