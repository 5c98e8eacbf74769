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
# Limits for RL training (Phase C's Lagrangian duals; the simulation ignores them): sharing work
# may cost a robot at most 10 % more mean compute power than running everything alone (local
# Baseline: 124 / 30 / 200 W, i.e. 144.8 / 35.0 / 233.1 Wh over 70 min, from
# benchmarks/calibrate_baseline.py), and at most 10 % of frames may miss their deadline. A limit
# at the Baseline itself is infeasible for any policy that completes more frames: the Baseline
# keeps its power low by dropping them.
constraints:
  energy_w: {husky: 137.0, jackal: 33.0, spot: 220.0}
  deadline_miss_rate: 0.1
