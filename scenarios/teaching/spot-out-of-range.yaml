# TEACHING: what happens when a robot walks out of Wi-Fi range and back?
#
# Spot patrols a long corridor: from beside the access point to 85 m away and back, over and
# over. With the defaults below (5 GHz, 80 MHz channel, path-loss exponent 3, Spot at 18 dBm +
# 2 dBi, receiving with 2 dBi), RSSI falls below the MCS0 sensitivity (-76 dBm at 80 MHz) at
# about 51 m, give or take the shadowing (its telemetry, once a second, first reports no link
# about 55 m out at seed 0):
#     RSSI(d) = 20 dBm + 2 dBi - [46.68 + 30 log10(d)] - shadowing
# Try:  cohortsim run spot-out-of-range --out results/range   and look at
#   - events: "leave:out-of-range" / "join:in-range" for spot: a dozen of each at seed 0, more
#     than the four round trips, because shadowing makes the link flap near the edge; they are
#     drawn on results/range/timeline.png and fleet-map.png;
#   - spot's offload_share: it can only offload while in range, so it is the lowest of the
#     three (no stage moves to or from Spot while it is out of range);
#   - reauctions: none at seed 0, and that is the lesson. As Spot walks away its RSSI falls,
#     its transfers get slower and its bids lose, so by the time the link drops Spot holds
#     nobody's work; a host never hands work to a bidder it cannot reach (the bid window masks
#     it out). A crash gives no such warning: compare fault-sprint's re-auctions.
# Then change network.path_loss.exponent to 2.5 (an open field) and watch the range grow:
#     cohortsim run spot-out-of-range --set network.path_loss.exponent=2.5
# Spot then loses its link only once, for 4 s at seed 0, and its success rises only from
# 11.2 % to 12.1 % (10.3 % alone): every robot's CLIP line is nearly full with its own frames,
# so there is little spare capacity for Spot to reach when it is in range (docs/model.md).
name: spot-out-of-range
description: Spot walks out of Wi-Fi range and back while Husky and Jackal stay near the AP.
duration_s: 900            # 15 minutes: about four round trips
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
    # out to x = 90 m (85 m from the AP) at walking pace, and back
    mobility: {kind: waypoints, points_m: [[90.0, 10.0]], speed_mps: 1.6, pause_s: 10.0, loop: true}
    pipelines: *pipelines
