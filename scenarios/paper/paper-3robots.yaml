# The COHORT paper's main experiment (sections V-VI): three hosts, each running the CLIP chain
# at 4 FPS and the Grounded-SAM chain at 2 FPS with a 1.8 s end-to-end budget, over 70 minutes,
# sharing one 5 GHz Wi-Fi access point. Robots patrol slowly with long stops (the paper's data
# mixes static and in-motion runs).
name: paper-3robots
description: Husky, Jackal and Spot as hosts; CLIP 4 FPS + SAM 2 FPS each; 70 simulated minutes.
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
#   everything alone (local Baseline: 124 / 30 / 200 W, i.e. 144.8 / 35.0 / 233.1 Wh over
#   70 min, from benchmarks/calibrate_baseline.py). A limit at the Baseline itself is
#   infeasible for any policy that completes more frames: the Baseline keeps its power low by
#   dropping them.
# - Deadlines: at most 40 % of all frames may miss (late, below the goal FPS, dropped or failed).
#   Feasible by capacity: a CLIP frame needs 10-26 ms of GPU (at most 0.1 GPU-s/s at 4 FPS), so
#   a schedule can serve every host's CLIP chain on time and miss at most the SAM third of all
#   frames (33 %), however SAM fares (each robot's own SAM chain alone needs 1.01-1.09 GPU-s/s:
#   SAM saturates the fleet). The auction misses 74 %, so the limit binds.
constraints:
  energy_w: {husky: 137.0, jackal: 33.0, spot: 220.0}
  deadline_miss_rate: 0.4
