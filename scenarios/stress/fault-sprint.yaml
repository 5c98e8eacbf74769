# A one-minute run with every membership change, for RL smoke tests and the env recipes: Husky
# crashes at 10 s and rejoins at 25 s, the laptop joins at 15 s and leaves at 45 s. Short enough
# that a learner sees whole episodes (about 1,700 auctions each) in a few seconds.
name: fault-sprint
description: A crash, a rejoin, a join and a leave in one minute (RL smoke tests).
duration_s: 60
seed: 0
telemetry_interval_s: 1.0
area: {width_m: 60.0, height_m: 40.0}
network:
  topology: ad_hoc
  bid_window_s: 0.05
  failure_detect_timeout_s: 0.5
fleet:
  - id: husky
    profile: husky
    role: host
    position_m: [20.0, 20.0]
    pipelines: &pipelines
      - {name: clip, stages: [clip_text, clip_vision, clip_classify], fps: 4.0, latency_budget_s: 1.8}
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder], fps: 2.0, latency_budget_s: 1.8}
  - id: jackal
    profile: jackal
    role: host
    position_m: [30.0, 20.0]
    mobility: {kind: random_waypoint, speed_min_mps: 0.5, speed_max_mps: 2.0, pause_s: 10.0}
    pipelines: *pipelines
  - id: spot
    profile: spot
    role: host
    position_m: [25.0, 10.0]
    pipelines: *pipelines
  - id: laptop
    profile: linux-laptop
    role: executor
    position_m: [25.0, 30.0]
faults:
  scheduled:
    - {at_s: 10.0, kind: fail, device: husky}
    - {at_s: 25.0, kind: join, device: husky}
    - {at_s: 15.0, kind: join, device: laptop}
    - {at_s: 45.0, kind: leave, device: laptop}
