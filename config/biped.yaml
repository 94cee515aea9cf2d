# Parameters of the biped stack, one section per node (ROS 2 params-file format).
# The core runner (`biped walk --mode core`) reads this same file, so every value has one
# source. Floats are written with a decimal point (rclpy parameters are typed).
/**:
  ros__parameters:
    control_period_s: 0.001          # 1 kHz control
    timing_mode: lockstep            # lockstep | realtime (every node)
    robot_description_path: ''       # empty: the installed urdf/passive_foot_biped.urdf
    stats_path: ''                   # loop statistics (JSON) at exit; biped walk sets one per node
    message_path: compiled           # compiled (biped_native) | python (the reference)
    compiled_ticks: true             # with compiled: ordinary ticks without Python (docs/realtime.md)
    # one quantity, one key: every node that reads it takes it from here (docs/parameters.md)
    contact_force_n: 20.0            # in contact above it: touchdown (planner), stance (estimator)
    safe_damping_nm_per_radps: 5.0   # safe mode tau = -d q_dot, drivers and controller
    imu:                             # ranges: the simulator saturates, the estimator faults
      gyro_range_radps: 5.236        # 300 deg/s
      accel_range_mps2: 78.45        # 8 g

sim_bridge:
  ros__parameters:
    physics:
      substeps: 1                    # 1 ms physics step
      integrator: implicitfast
      solver_iterations: 50
      solver_tolerance: 1.0e-10
      cone: elliptic
      impratio: 10.0                 # firmer friction: no stance-foot creep (docs/estimator.md)
      noslip_iterations: 10          # and no slip left inside the cone (docs/estimator.md)
    contact:
      friction: 1.0
      torsional_friction_m: 0.02     # resists foot yaw (paper section II)
      solref_timeconst_s: 0.005
      solref_dampratio: 1.0
    initial:
      hip_roll_rad: 0.0
      hip_pitch_rad: -0.35
      knee_rad: 0.7
    imu:                             # LORD MicroStrain 3DM-GX5-25 datasheet (docs/estimator.md)
      enabled: true
      rate_hz: 1000.0
      gyro_noise_density_radps: 8.7e-05        # 0.005 deg/s/sqrt(Hz)
      gyro_bias_walk_radps: 3.9e-06            # 8 deg/h in-run bias stability
      accel_noise_density_mps2: 0.00025        # 25 ug/sqrt(Hz)
      accel_bias_walk_mps2: 3.9e-05            # 0.04 mg
      attitude_error_rad: [0.0044, 0.0044, 0.014]   # +-0.25 deg roll/pitch, +-0.8 deg heading
      attitude_error_time_s: 1.0
    encoder:
      resolution_rad: 9.59e-05                 # 16 bit per turn

state_estimator:
  ros__parameters:
    sensing:
      ground_truth: false            # true: /odom relays the simulator's /sim/odom (comparison)
    kalman_backend: compiled         # compiled (biped_native) | numpy (the reference)
    attitude_time_constant_s: 10.0
    acceleration_noise_mps2: 0.1
    position_noise_m: 0.001
    stance_foot_noise_mps: 0.005
    swing_foot_noise_mps: 10.0
    kinematics_noise_m: 0.01
    ground_height_noise_m: 0.01
    ground_gate_m: 0.005
    ground_gate_timeout_s: 1.0
    contact_settle_s: 0.03
    divergence_nis: 3.0
    divergence_time_s: 0.05
    slip_nis: 2.5
    slip_time_s: 0.005
    slip_limit: 2
    max_gap_s: 0.05
    joint_speed_range_radps: 100.0
    joint_limit_margin_rad: 0.2
    foot_force_range_n: 5000.0

wbos_controller:
  ros__parameters:
    backend: compiled                # compiled (biped_native) | numpy (the reference)
    task:
      com_height_m: 0.9              # paper V.A
      pitch_rad: 0.0
      roll_rad: 0.0
    gains:                           # r = [z_CoM, pitch, roll, x_foot, y_foot, z_foot]
      kp: [400.0, 400.0, 400.0, 900.0, 900.0, 900.0]
      kd: [80.0, 40.0, 40.0, 60.0, 60.0, 60.0]   # z_CoM overdamped: the CoM band (docs/wbos.md)
    safety:
      max_condition_number: 1.0e6
      min_normal_force_n: 30.0
      max_friction_ratio: 0.7        # friction guard, under the floor's 1.0 (docs/wbos.md)
      recovery_time_s: 0.1
      planner_timeout_s: 0.05
    introspection:
      publish_every: 10              # /wbos/* every 10 ticks (docs/realtime.md, message budget)
    command_token: ''                # biped walk draws one per run (docs/safety.md)
    added_delay_s: 0.0               # > 0: a controller made slow on purpose (tests)

foot_placement_planner:
  ros__parameters:
    planner_backend: compiled        # compiled (biped_native) | python (the reference)
    swing:
      alpha_m: 0.2                   # paper V
      omega_f_radps: 30.0            # paper V
      velocity_feedforward: 0.0
      landing_depth_m: 0.03
      horizontal_time_s: 0.1
    placement:
      lambda_scale: 1.0              # lambda = 1 / omega (paper IV.C)
      station_gain: 0.2
      station_near_m: 0.15           # beyond it the gain is station_far_gain (docs/planner.md)
      station_far_gain: 0.1
      station_damping_s: 0.05        # damps the return to station (docs/planner.md)
      damping_filter_s: 0.2
      lateral_offset_m: 0.07
      max_leg_length_m: 0.97         # l of eq. (10)
      min_step_width_m: 0.05         # the legs' collision limit: two shank radii
      step_width_margin_m: 0.075     # narrower targets saturate smoothly (docs/planner.md)
      heading_gain: 0.2              # hold the starting heading by foot placement [m/rad]
    velocity:                        # /cmd_vel (docs/planner.md)
      max_forward_mps: 0.6
      max_backward_mps: 0.4
      max_sideways_mps: 0.4
      max_accel_mps2: 0.25
      timeout_s: 0.5
      step_time_s: 0.2
    gait:
      min_swing_time_s: 0.05
      first_swing: left
    introspection:
      publish_every: 10              # /planner/foot_target every 10 ticks

robot_tf:
  ros__parameters:
    rate_hz: 100.0                   # /tf per second of state time (docs/viewing.md)
    truth_prefix: sim/               # the simulator's true robot as sim/base_link ...
    marker_rate_hz: 20.0             # /viz/markers: foot target, CoM, support polygon

recorder:
  ros__parameters:
    bag_path: ''                     # empty = bags/rosbag2_<date>-<time>
    topics: ['/clock', '/joint_states', '/imu', '/odom', '/foot_contact/left',
             '/sim/odom', '/foot_contact/right', '/joint_commands', '/planner/swing_reference',
             '/planner/foot_target', '/planner/touchdown', '/cmd_vel', '/wbos/task_reference',
             '/wbos/task_state', '/wbos/com', '/wbos/grf', '/wbos/status', '/sim/com',
             '/sim/push', '/sim/scenario', '/diagnostics', '/rosout', '/tf', '/tf_static',
             '/robot_description', '/viz/markers']
    compression: zstd
    chunk_size_bytes: 1048576
    flush_interval_s: 1.0            # what a SIGKILL can lose at most
    discovery_period_s: 0.05
    queue_depth: 1000
    volatile_qos: best_effort        # a reliable writer keeps no acks for the recorder (docs/bags.md)
    batch_period_s: 0.005
    max_file_size_bytes: 0           # 0: one file; else split (rosbag2's --max-bag-size)
    max_file_duration_s: 0.0         # 0: no limit (rosbag2's --max-bag-duration)
    min_free_bytes: 33554432         # a full disk: stop recording with 32 MiB left (docs/bags.md)
