# Paper V.A with sensing noise: zero-mean white noise on measured joint positions and
# velocities at the paper's levels (position noise peaking near 7 % of each joint's peak
# excursion, velocity noise near 10 % of its peak velocity; calibration in
# docs/scenarios.md). Seeded.
duration_s: 300.0
seed: 0
settle_time_s: 5.0
noise:
  enabled: true
  scale: 1.0
