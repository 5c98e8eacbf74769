# A short stress test of the fault machinery: a crash mid-run, a graceful leave, a laptop that
# joins late, random crash/repair cycles on every device, and Spot walking to the far corner
# of a large area (its link drops out of range and comes back). Ad-hoc radio, no AP.
name: fault-storm
description: Crashes, leaves, joins, random MTBF/MTTR and an out-of-range walk in 10 minutes.
duration_s: 600
seed: 0
telemetry_interval_s: 1.0
area: {width_m: 400.0, height_m: 60.0}
network:
  topology: ad_hoc
  bid_window_s: 0.05
  failure_detect_timeout_s: 0.5
fleet:
  - id: husky
    profile: husky
    role: host
    position_m: [20.0, 30.0]
    pipelines: &pipelines
      - {name: clip, stages: [clip_text, clip_vision, clip_classify], fps: 4.0, latency_budget_s: 1.8}
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder], fps: 2.0, latency_budget_s: 1.8}
  - id: jackal
    profile: jackal
    role: host
    position_m: [30.0, 30.0]
    mobility: {kind: random_waypoint, speed_min_mps: 0.5, speed_max_mps: 2.0, pause_s: 10.0}
    pipelines: *pipelines
  - id: spot
    profile: spot
    role: host
    position_m: [25.0, 20.0]
    # walks 350 m out (beyond radio range at exponent 3) and back, twice in the run
    mobility: {kind: waypoints, points_m: [[390.0, 20.0]], speed_mps: 1.6, loop: true}
    pipelines: *pipelines
  - id: laptop
    profile: linux-laptop
    role: executor
    position_m: [25.0, 35.0]
faults:
  scheduled:
    - {at_s: 120.0, kind: fail, device: husky}
    - {at_s: 200.0, kind: join, device: husky}
    - {at_s: 150.0, kind: join, device: laptop}
    - {at_s: 400.0, kind: leave, device: laptop}
  random:
    - {device: "*", mtbf_s: 900.0, mttr_s: 60.0}
