# The round trip of `cohortsim calibrate` (tests/recordings/test_round_trip.py). Jackal hosts
# CLIP and SAM at the paper's frame rates while it drives away from the access point and back
# (4 to 49 m, pausing 15 s at each end, so that motion power can be told from the platform's).
# Husky, idle near the access point, takes what the auction sends it. Jackal's GPU is busy about
# three quarters of the time, so its power is seen both idle and busy, and about 83 % of its
# frames succeed, so a wrong profile shows in the success. The radio's parameters differ from
# the defaults on purpose: a fit that only returned the defaults would fail. Its export is
# tests/data/recording/roundtrip.mcap (python -m tests.recordings.make_data writes it again).
name: roundtrip
description: Jackal drives away from the access point and back, hosting CLIP and SAM; Husky helps.
duration_s: 300
telemetry_interval_s: 0.1   # many radio samples: the path-loss fit's error shrinks with them
seed: 0
area: {width_m: 60.0, height_m: 40.0}
network:
  topology: access_point
  access_point_position_m: [5.0, 20.0]
  path_loss: {exponent: 2.7, reference_loss_db: 45.0}
  shadowing: {sigma_db: 3.0, correlation_time_s: 0.1, step_s: 0.1}
  rtt: {base_s: 0.005, knee_dbm: -62.0, slope_s_per_db: 0.003}
fleet:
  - id: jackal
    profile: stage/jackal
    role: host
    position_m: [9.0, 20.0]
    mobility: {kind: waypoints, points_m: [[54.0, 20.0]], speed_mps: 1.0, loop: true, pause_s: 15.0}
    pipelines:
      - {name: clip, stages: [clip_text, clip_vision, clip_classify], fps: 4.0, latency_budget_s: 1.8}
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder], fps: 2.0, latency_budget_s: 1.8}
  - id: husky
    profile: stage/husky
    role: executor
    position_m: [7.0, 24.0]
