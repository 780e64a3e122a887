# ANYmal B with joint-position control (see sparsevis/envs/robot.py).
source: bundled          # bundled (shipped collision model) | menagerie (mujoco_menagerie, MENAGERIE_ROOT)
kp: 100.0                # N m / rad, PD stiffness (the shipped actuators' gain)
kd: 2.0                  # N m s / rad, PD damping
torque_limit: 40.0       # N m
action_scale: 0.5        # rad per unit action, offset from the nominal pose
action_clip: 3.0         # actions clipped to +-action_clip before scaling
foot_condim: 3           # feet: sliding friction only (RaiSim's point contact); Menagerie's 6 is ~3.5x slower
# HAA, HFE, KFE for LF, RF, LH, RH (rad): stands at ~0.46 m base height on flat ground.
nominal_pose: [0.0, 0.4, -0.8, 0.0, 0.4, -0.8, 0.0, -0.4, 0.8, 0.0, -0.4, 0.8]
