# What if Jackal's battery were smaller, and the radio worse? A 3 x 2 grid, two schedulers,
# two seeds: 24 runs of 10 simulated minutes. A flat battery stops the robot: its FPS over the
# run falls (success rate counts only the frames it produced while up).
#   cohortsim sweep sweeps/jackal-battery.yaml --jobs 2
#   cohortsim plot-sweep results/jackal-battery.csv --metric jackal.clip.fps \
#       --param fleet.jackal.battery.capacity_wh
name: jackal-battery
base: paper-3robots
duration_s: 600
schedulers: [local, auction]
seeds: 2
parameters:
  - path: fleet.jackal.battery.capacity_wh
    values: [10.0, 20.0, 270.0]
  - path: network.path_loss.exponent
    values: [3.0, 3.5]
