# Walking where it is told to go: a profile of velocity commands (/cmd_vel, heading frame),
# with the sensor noise of the paper's noise scenario. Forward up to 0.5 m/s, sideways up to
# 0.3 m/s, and back to a stop; each step is held long enough to settle (command.settle_s).
duration_s: 66.0
noise:
  enabled: true
command:
  profile_time_s: [2.0, 12.0, 22.0, 32.0, 42.0, 52.0]
  profile_vx_mps: [0.3, 0.5, 0.0, 0.0, -0.2, 0.0]
  profile_vy_mps: [0.0, 0.0, 0.3, -0.3, 0.0, 0.0]
