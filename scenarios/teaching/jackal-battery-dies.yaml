# TEACHING: a battery-limited robot dies mid-mission; a laptop joins to take up the slack.
#
# Jackal carries a small 25 Wh pack here (the real one is 270 Wh). It draws ~30 W of compute
# plus ~34 W of platform power, so it reaches its 5 % cutoff after roughly 20 minutes. At the
# cutoff it shuts down: a failure. Its own frames in flight fail (7 at seed 0). Stages it
# holds for others would be lost, and their hosts would re-auction them after the heartbeat
# timeout (network.failure_detect_timeout_s); at seed 0 it holds none at that instant, since
# its stages for others last milliseconds (fault-sprint's crash loses two). No frame
# disappears either way: generated = completed + dropped + failed + in_flight.
# At minute 30 an executor-only laptop joins (its first scheduled event is a join, so it
# starts outside the fleet) and starts winning offloaded stages.
# Try:  cohortsim run jackal-battery-dies --out results/battery
#   - events: "fail:battery" for jackal, "join" for laptop at 1800 s,
#   - devices.jackal.final_soc is the 0.05 cutoff; devices.laptop.stages_run > 0.
name: jackal-battery-dies
description: Jackal's battery dies at about minute 20; a laptop joins at minute 30.
duration_s: 2700           # 45 minutes
seed: 0
area: {width_m: 60.0, height_m: 40.0}
network:
  topology: access_point
  access_point_position_m: [30.0, 20.0]
fleet:
  - id: husky
    profile: husky
    role: host
    position_m: [20.0, 15.0]
    pipelines: &pipelines
      - {name: clip, stages: [clip_text, clip_vision, clip_classify], fps: 4.0, latency_budget_s: 1.8}
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder], fps: 2.0, latency_budget_s: 1.8}
  - id: jackal
    profile: jackal
    role: host
    position_m: [25.0, 20.0]
    battery: {capacity_wh: 25.0}   # a what-if: one tenth of the real pack
    pipelines: *pipelines
  - id: spot
    profile: spot
    role: host
    position_m: [35.0, 12.0]
    pipelines: *pipelines
  - id: laptop
    profile: linux-laptop
    role: executor
    position_m: [31.0, 22.0]
faults:
  scheduled:
    - {at_s: 1800.0, kind: join, device: laptop}   # minute 30
