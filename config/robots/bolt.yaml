# ODRI's Bolt (Open Dynamic Robot Initiative, open-dynamic-robot-initiative.github.io): an
# open-source point-foot biped of about 1.25 kg, hip abduction (HAA), hip flexion (HFE) and
# knee (KFE) per leg, no ankle, legs of 2 x 0.2 m. Its URDF and meshes are those published in
# the example-robot-data package (pip install example-robot-data; docs/robots.md).
urdf: package://example-robot-data/robots/bolt_description/robots/bolt.urdf
robot:
  base_frame: base_link
  # left leg (FL_) then right (FR_), each hip roll, hip pitch, knee
  actuated_joints: [FL_HAA, FL_HFE, FL_KFE, FR_HAA, FR_HFE, FR_KFE]
  passive_joints: []                    # no ankle: the foot is fixed to the lower leg
  contact_frames: [FL_FOOT, FR_FOOT]    # the centre of the round foot
  sole_frames: [FL_FOOT, FR_FOOT]
  foot_bodies: [FL_FOOT, FR_FOOT]
  # the URDF's 1000 are placeholders: ODRI's actuator module (a 9:1 belt drive on a brushless
  # motor of 0.025 N m/A at 12 A) gives 2.7 N m (Grimminger et al., "An Open Torque-Controlled
  # Modular Robot Architecture for Legged Locomotion Research", RA-L 2020)
  effort_limits_nm: [2.7, 2.7, 2.7, 2.7, 2.7, 2.7]
  contact_height_m: 0.016               # the foot's radius (the URDF has no sole frame)
size:
  com_height_m: 0.30                    # the stack's parameters scaled by similarity
parameters:
  initial.hip_roll_rad: -0.3           # the feet under the hips, as the published standing pose
  # the standing pose: the knee bends backward on Bolt (its KFE axis)
  initial.hip_pitch_rad: 0.88         # the CoM over the feet
  initial.knee_rad: -1.6
  # eq. (10)'s l: the torso origin to the foot's centre with the knee still bent (0.44 m
  # straight); the scaled paper value (0.32 m) would leave Bolt's foot almost no reach
  placement.max_leg_length_m: 0.38
