# TEACHING: mobility from a trace. Spot follows a patrol given as (t, x, y) samples.
#
# spot-patrol.csv (beside this file) holds nine samples: t, x_m, y_m. Between two samples Spot
# walks a straight line at constant speed; a repeated position is a stop. Here it walks out to
# a first inspection stop at x = 50 m (45 m from the access point) for 30 s, on to a far stop at
# x = 80 m (75 m away, beyond Spot's range of about 51 m) for 60 s, and back the same way. A
# trace can also be a robot's odometry: `file:` may name a rosbag2 folder, an .mcap file or a
# CSV-layout folder (docs/recordings.md), whose /<id>/odom is read (`device:` picks another id).
# Run it:   cohortsim run spot-patrol-trace --out patrol
#   - at the first stop the link sits at the edge of range and flaps: out of range at 52 s, back
#     at 58 s, out at 63 s, back at 69 s; then out from 75 s to 172 s, all the way to the far
#     stop and back, and flapping once more at the first stop on the way home (184-200 s);
#   - while Spot is out of range (75-172 s) none of its stages runs elsewhere and none of the
#     others' runs on Spot: the protocol masks it out of every auction;
#   - the auction gains little here whether Spot is in range or not: 23 / 12 / 10 % success
#     against 20 / 14 / 11 % under the local Baseline (seed 0). Every robot's CLIP node is
#     nearly full with its own frames, so there is little spare capacity to trade
#     (congested-channel has the lesson).
name: spot-patrol-trace
description: Spot follows a patrol given as a trace (t, x, y), out of Wi-Fi range at its far stop and back.
duration_s: 300
seed: 0
area: {width_m: 100.0, height_m: 20.0}
network:
  topology: access_point
  access_point_position_m: [5.0, 10.0]
  shadowing: {sigma_db: 3.0, correlation_time_s: 10.0}   # some fading on top of distance
faults:
  out_of_range_leave_s: 3.0   # a link down this long is reported as a radio leave
fleet:
  - id: husky
    profile: husky
    role: host
    position_m: [8.0, 8.0]
    pipelines: &pipelines
      - {name: clip, stages: [clip_text, clip_vision, clip_classify], fps: 4.0, latency_budget_s: 1.8}
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder], fps: 2.0, latency_budget_s: 1.8}
  - id: jackal
    profile: jackal
    role: host
    position_m: [10.0, 12.0]
    pipelines: *pipelines
  - id: spot
    profile: spot
    role: host
    position_m: [10.0, 10.0]
    mobility: {kind: trace, file: spot-patrol.csv}   # starts at position_m, as it must
    pipelines: *pipelines
