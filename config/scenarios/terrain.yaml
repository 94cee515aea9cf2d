# Paper V.B, Figs. 8-9: an obstacle box the controller and planner know nothing about (only
# the simulator has it). It rises at t >= time_s, while the right foot is in the air, where
# that foot lands when stepping in place; the robot steps on it and keeps walking, and the
# swings that end on the box are shorter (early landing). 1.5, 2 and 3 cm on seeds 0-2: 8 of
# the 9 walk 60 s; this one (1.5 cm, seed 0) ends in the controller's guard at 48.6 s, when
# the estimate's drift has carried the robot onto the box's front edge (docs/estimator.md,
# docs/benchmarks.md).
duration_s: 60.0
seed: 0
settle_time_s: 5.0
terrain:
  enabled: true
  time_s: 10.0
  obstacle_height_m: 0.015
  obstacle_x_m: 0.06
  obstacle_y_m: -0.09
  obstacle_length_m: 0.2
  obstacle_width_m: 0.1
