# The COHORT paper's main experiment (sections V-VI): three hosts, each running the CLIP chain
# at 4 FPS and the Grounded-SAM chain at 2 FPS with a 1.8 s end-to-end budget, over 70 minutes,
# sharing one 5 GHz Wi-Fi access point. Robots patrol slowly with long stops (the paper's data
# mixes static and in-motion runs). Every stage runs as what it is in the paper's system, a ROS 2
# callback (docs/model.md): each module is a node with its own single-threaded executor line; a
# callback deserializes its input and pre-processes on the CPU, runs its kernels on a GPU
# time-sliced between the nodes, then post-processes and serializes its output. The profiles'
# free costs were fitted on the paper's local Baseline only (benchmarks/fit_baseline.py), so
# Table I's GPU % and energy and Fig. 8's Baseline success hold together.
# paper-3robots-stage is the same mission under the older stage model (a what-if).
name: paper-3robots
description: Husky, Jackal and Spot as hosts; CLIP 4 FPS + SAM 2 FPS each, as ROS 2 callbacks; 70 simulated minutes.
duration_s: 4200          # 70 min (paper Table I window)
seed: 0
telemetry_interval_s: 1.0
area: {width_m: 60.0, height_m: 40.0}
network:
  topology: access_point
  access_point_position_m: [30.0, 20.0]
  bid_window_s: 0.02
fleet:
  - id: husky
    profile: husky
    role: host
    position_m: [20.0, 15.0]
    mobility: {kind: waypoints, points_m: [[40.0, 15.0], [40.0, 25.0], [20.0, 25.0]], speed_mps: 1.0, pause_s: 120.0, loop: true}
    pipelines: &pipelines
      - {name: clip, stages: [clip_text, clip_vision, clip_classify], fps: 4.0, latency_budget_s: 1.8}
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder], fps: 2.0, latency_budget_s: 1.8}
  - id: jackal
    profile: jackal
    role: host
    position_m: [25.0, 20.0]
    mobility: {kind: waypoints, points_m: [[35.0, 30.0], [45.0, 20.0]], speed_mps: 1.0, pause_s: 120.0, loop: true}
    pipelines: *pipelines
  - id: spot
    profile: spot
    role: host
    position_m: [35.0, 12.0]
    mobility: {kind: waypoints, points_m: [[25.0, 10.0], [30.0, 28.0]], speed_mps: 0.8, pause_s: 120.0, loop: true}
    pipelines: *pipelines
# The offloading protocol: each bidder offers to run a stage where it always runs it (its
# default processor), as the paper's auction does (section IV-A). `--set protocol.offer=processor`
# is the what-if in which an idle CPU may be offered instead.
protocol:
  offer: device
# Limits for RL training (Phase C's Lagrangian duals; the simulation ignores them).
# - Energy: sharing work may cost a robot at most 10 % more mean compute power than running
#   everything alone (local Baseline: 119.7 / 29.7 / 179.6 W, i.e. 139.7 / 34.6 / 209.5 Wh over
#   70 min, mean of seeds 0-2, from benchmarks/calibrate_baseline.py).
# - Deadlines: at most 75 % of all frames may miss (late, below the goal FPS, dropped or failed).
#   No schedule of this fleet brings SAM to its 2 FPS goal (each Grounding DINO line passes
#   0.3-0.6 frames a second), so a third of the frames always miss; the local Baseline misses
#   85 % and the auction 83 %, so the limit binds without asking for SAM.
# - No robot and no pipeline worse off than running alone: each host misses at most what it
#   misses in the local Baseline (success 21.5 / 11.6 / 10.4 %, floors 22 / 12 / 11 %), and so
#   does CLIP over the fleet (Baseline 21.3 % success). SAM has no limit of its own: it misses
#   every frame under every scheduler of this fleet, so any limit below 1 cannot be met.
constraints:
  energy_w: {husky: 132.0, jackal: 33.0, spot: 198.0}
  deadline_miss_rate: 0.75
  pipeline_miss_rate: {clip: 0.78}
  host_miss_rate: {husky: 0.78, jackal: 0.88, spot: 0.89}
