# TEACHING: when does offloading stop paying? On a congested, slow channel.
#
# The same three robots as paper-3robots, but the Wi-Fi is poor: a 20 MHz channel with one
# spatial stream, walls (path-loss exponent 3.5) and only 30 % of the PHY rate left after
# contention from other networks (phy.efficiency). A raw 640x480 frame (921,600 B) then takes
# hundreds of milliseconds per hop, and every transfer queues for the one shared channel.
#     goodput = PHY rate(MCS) x spatial streams x efficiency
# Compare:  cohortsim run congested-channel -s local   and   -s auction
#   - network.bytes_moved falls to about 1/38 of paper-3robots' and the offload shares drop
#     (Husky's to almost nothing): moving a frame now costs more than running it at home, so
#     only the tiny CLIP tensors (tokens, embeddings) still travel; bidders away from the input
#     lose;
#   - the auction lands at the local Baseline (20.2 / 11.4 / 11.6 % against 20.9 / 12.9 / 10.5 %,
#     seed 0): collaboration has stopped paying. Jackal, which gains the most on a clear channel
#     (paper-3robots over the same 10 minutes: 20.2 / 15.2 / 14.0 %), loses the most here.
#   - Even the clear channel pays little, and that is the second lesson: every robot's CLIP
#     node is nearly saturated by its own frames (docs/model.md), so a peer has little spare
#     capacity to give. --set protocol.offer=processor does not help either (20.4 / 11.1 /
#     10.9 %): a module's GPU and CPU placements share the node's one executor line, so an idle
#     CPU adds no capacity to a full line. (Under the stage model, paper-3robots-stage's
#     profiles, it did: there the GPU was the bottleneck and the CPU a second queue.)
# To bring offloading back, widen the channel and clear the air together:
#     --set network.phy.channel_width_mhz=80 --set network.phy.efficiency=0.6
#   23 times the bytes travel again and every offload share rises (Husky's from 0.1 % to 6 %),
#   but success hardly moves (19.9 / 12.6 / 12.0 %, seed 0); either change alone moves 4 or 8
#   times the bytes.
# The GA moves about a sixth of Jackal's stages to Husky and Spot over a channel on air 17 % of
# the time, and scores like the Baseline (21.4 / 13.0 / 10.5 %, seed 0).
name: congested-channel
description: paper-3robots on a slow, contended 20 MHz channel where offloading stops paying.
duration_s: 600
seed: 0
area: {width_m: 60.0, height_m: 40.0}
network:
  topology: access_point
  access_point_position_m: [30.0, 20.0]
  path_loss: {exponent: 3.5}
  phy: {channel_width_mhz: 20, spatial_streams: 1, efficiency: 0.3}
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
    position_m: [25.0, 25.0]
    pipelines: *pipelines
  - id: spot
    profile: spot
    role: host
    position_m: [38.0, 12.0]
    pipelines: *pipelines
