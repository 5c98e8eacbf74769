# What if the robots could offer their CPU? The paper's protocol has each bidder offer to run a
# stage where it always runs it (protocol.offer: device). With `processor`, a bidder offers the
# quicker of its processors at bid time, so an idle CPU can take light CLIP stages off a busy
# GPU. Four schedulers x two rules x three seeds of the 70-minute mission (24 runs, about 7
# minutes on 2 cores); the rl policy is the shipped one, trained under the paper's rule only.
# Under the callback model the rule hardly matters (docs/paper.md); set `base:
# paper-3robots-stage` for the stage model, where it moved the auction from 28 to 96 %.
#   cohortsim sweep sweeps/offer-rule.yaml --jobs 2
#   cohortsim plot-sweep results/offer-rule.csv --param protocol.offer \
#       --metric husky.success_rate,jackal.success_rate,spot.success_rate --out docs/offer-rule --force
name: offer-rule
base: paper-3robots
schedulers: [local, auction, ga, rl]
seeds: 3
parameters:
  - path: protocol.offer
    values: [device, processor]
