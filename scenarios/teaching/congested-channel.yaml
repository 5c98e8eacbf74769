# TEACHING: when does offloading stop paying? On a congested, slow channel.
#
# The same three robots as paper-3robots, but the Wi-Fi is poor: a 20 MHz channel with one
# spatial stream, walls (path-loss exponent 3.5) and only 30 % of the PHY rate left after
# contention from other networks (phy.efficiency). A raw 640x480 frame (921,600 B) then takes
# hundreds of milliseconds per hop, and every transfer queues for the one shared channel.
#     goodput = PHY rate(MCS) x spatial streams x efficiency
# Compare:  cohortsim run congested-channel -s local   and   -s auction
#   - network.bytes_moved falls to about 1/280 of paper-3robots' and the offload shares drop:
#     moving a frame now costs more than running it at home, so only the tiny CLIP tensors
#     (tokens, embeddings) still travel; bidders away from the input lose;
#   - Spot, which needs its peers most, loses the most success, and the auction lands at about
#     the local Baseline (18 / 8.5 / 8.5 % against 20 / 8 / 8 %, seed 0): collaboration has
#     stopped paying. With --set protocol.offer=processor each robot's own idle CPU takes the
#     light CLIP stages off its saturated GPU, with no radio involved: 98 / 92 / 80 %.
# To bring offloading back, widen the channel and clear the air together:
#     --set network.phy.channel_width_mhz=80 --set network.phy.efficiency=0.6
#   114 times the bytes travel again, every offload share rises (Husky's doubles), and Jackal's
#   and Spot's success more than doubles (23 / 20 / 19 %, seed 0). Either change alone moves many
#   more bytes (20 or 41 times) but hardly changes who runs what.
# The GA and the RL policy score otherwise, and the channel figure (run --out) shows why:
#   - the GA moves about a tenth of Jackal's stages to Husky and Spot over a channel on air 58 %
#     of the time: Jackal rises to 30 %, Husky falls to 14 % (14 / 30 / 11 %);
#   - the RL policy sends Husky's and Spot's SAM stages to Jackal. The channel is then on air
#     94 % or more of every bin, with more airtime queued than the 1.8 s budget in most bins,
#     so those SAM frames miss; but Husky's and Spot's GPUs are freed for CLIP, which meets its
#     goal (64 / 2 / 48 %). Jackal, which runs the extra SAM, collapses. A robot's success pools
#     its frames and CLIP runs at twice SAM's rate, so shedding SAM through the channel scores:
#     that is load shedding, not collaboration paying.
name: congested-channel
description: paper-3robots on a slow, contended 20 MHz channel where offloading rarely pays.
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
