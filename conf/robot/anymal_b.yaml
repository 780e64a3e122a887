# ANYmal B with joint-position control (see sparsevis/envs/robot.py).
source: bundled          # bundled (shipped collision model) | menagerie (mujoco_menagerie, MENAGERIE_ROOT)
kp: 50.0                 # N m / rad, PD stiffness: the paper's P (raisimGymTorch's ANYmal example)
kd: 0.2                  # N m s / rad, PD damping: the paper's D
torque_limit: 40.0       # N m
action_scale: 0.3        # rad per unit action, offset from the nominal pose (raisimGymTorch's actionStd)
action_clip: 3.0         # actions clipped to +-action_clip before scaling
foot_condim: 3           # feet: sliding friction only (RaiSim's point contact); Menagerie's 6 is ~3.5x slower
# HAA, HFE, KFE for LF, RF, LH, RH (rad): stands at ~0.45 m base height on flat ground.
nominal_pose: [0.0, 0.4, -0.8, 0.0, 0.4, -0.8, 0.0, -0.4, 0.8, 0.0, -0.4, 0.8]
