# What-if: paper-3robots under the stage model (docs/model.md), the model cohortsim had before
# the callback model became the default. A stage holds its device's one GPU slot for its whole
# service and the CPU is not a resource, so every GPU sits near 100 % busy (Table I: 23-51 %),
# CLIP's short stages wait behind SAM's long ones, and CLIP rather than SAM is the pipeline that
# fails. The profiles in devices/stage/ were fitted around that saturated GPU. Kept to show what
# the compute model changes; docs/paper.md compares the two.
name: paper-3robots-stage
description: paper-3robots under the stage model (a stage holds a whole GPU; what-if).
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
    profile: stage/husky
    role: host
    position_m: [20.0, 15.0]
    mobility: {kind: waypoints, points_m: [[40.0, 15.0], [40.0, 25.0], [20.0, 25.0]], speed_mps: 1.0, pause_s: 120.0, loop: true}
    pipelines: &pipelines
      - {name: clip, stages: [clip_text, clip_vision, clip_classify], fps: 4.0, latency_budget_s: 1.8}
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder], fps: 2.0, latency_budget_s: 1.8}
  - id: jackal
    profile: stage/jackal
    role: host
    position_m: [25.0, 20.0]
    mobility: {kind: waypoints, points_m: [[35.0, 30.0], [45.0, 20.0]], speed_mps: 1.0, pause_s: 120.0, loop: true}
    pipelines: *pipelines
  - id: spot
    profile: stage/spot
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
