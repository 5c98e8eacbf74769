# The paper's stress row of Table II: every host adds a YOLOv8-L detection stage to the six
# CLIP and SAM stages. It is modelled as a fourth stage of the SAM chain (it reads the camera
# frame from the host, like the detector), so each SAM frame now needs detector, encoder,
# decoder and YOLO within the same 1.8 s budget. The original header follows.
#
# The COHORT paper's main experiment (sections V-VI): three hosts, each running the CLIP chain
# at 4 FPS and the Grounded-SAM chain at 2 FPS with a 1.8 s end-to-end budget, over 70 minutes,
# sharing one 5 GHz Wi-Fi access point. Robots patrol slowly with long stops (the paper's data
# mixes static and in-motion runs). Every stage runs as a ROS 2 callback (executor lines, CPU
# phases, a time-sliced GPU; docs/model.md), on the bundled profiles.
name: paper-yolo-stress
description: paper-3robots with a YOLOv8-L stage added to every host's SAM chain.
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
      # the result returned is the SAM mask (307,200 B) plus the YOLO detections (1,024 B)
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder, yolo], fps: 2.0, latency_budget_s: 1.8, output_bytes: 308224}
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
# The paper's offloading protocol: bidders offer their default processor (section IV-A).
protocol:
  offer: device
