# The paper's environment (Sec. II). Mounted at `env` of every primary config.
defaults:
  - env_schema
  - /robot@robot: anymal_b     # typed by env_schema (EnvConfig.robot), as are sensor and terrain
  - /sensor@sensor: fan11
  - /terrain@terrain: paper
  - _self_

num_envs: 100            # sub-environments stepped in one process, one TensorDict per step
physics_dt: 0.0025       # s, 400 Hz physics
control_dt: 0.01         # s, 100 Hz policy and PD targets
episode_length_s: 8.0    # s, time limit (truncation)
spawn_height: 0.50       # m, initial base height; the nominal pose settles at ~0.46 m
# Initial-state noise of every episode, uniform in [-a, a]; 0 (the paper states none) starts
# every episode in the nominal pose facing +x.  Evaluation sets it (conf/evaluate.yaml) so
# that repetitions of a deterministic policy on flat ground are not one episode repeated.
init_noise:
  joint_pos: 0.0         # rad, added to each joint of the nominal pose
  base_yaw: 0.0          # rad, initial heading (the heading reference follows it; a course stays along +x)
goal: end                # key of TerrainSpec.goals that success is measured against
# Not in the paper: also observe `privileged`, the terrain around the robot (heights along its
# heading, foot clearances, the obstacle height; sparsevis/envs/privileged.py), for an
# asymmetric critic. The policy never reads it. conf/critic/privileged.yaml turns it on.
privileged_obs: false
# Which simulator steps the robots: mujoco (C MuJoCo, one compiled model per robot, the
# default) or warp (MuJoCo Warp, every robot a world on one device: make_env(..., device=
# "cuda"); pip install -e ".[warp]"; docs/warp.md). Both are the same composer Task.
backend: mujoco
# Terrain levels (not in the paper; legged_gym's terrain curriculum): obstacle sizes that
# follow each robot's own successes, e.g. risers from 2 cm up. null: the terrain config alone.
# See sparsevis/envs/terrain_levels.py; conf/curriculum/ has no say in it (an env concern).
terrain_levels: null

# Runaway physics (not in the paper): finite but unphysical states that MuJoCo does not flag.
# A base faster than max_speed, beyond the ground plane (terrain.ground_size) or with its
# height outside [min_height, max_height] ends the episode as diverged (reward 0, terminated).
runaway:
  max_speed: 50.0        # m/s, base linear speed
  min_height: -1.0       # m, base z
  max_height: 20.0       # m
# Not in the paper: domain randomisation, off at these values (sparsevis/envs/randomize.py;
# +randomize=legged_gym sets legged_gym's ranges). Per episode, uniform in [low, high]:
randomize:
  friction_scale: [1.0, 1.0]   # x the sliding friction of the feet and the terrain
  payload_kg: [0.0, 0.0]       # kg added to the base's mass
  motor_strength: [1.0, 1.0]   # x each joint's torque (its gains and its limit), drawn per joint
  ray_pitch_deg: [0.0, 0.0]    # deg the ray fan's mount is pitched (> 0: further down)
  push_interval_s: 0.0         # s between pushes (0: none)
  push_velocity: 0.0           # m/s, a push sets the base's planar velocity uniform in [-v, v]^2

# The default task when no curriculum drives the env: a terrain and uniform command ranges.
task:
  terrain: flat
  vx: [0.0, 0.7]         # m/s, heading frame
  vy: [0.0, 0.0]         # m/s, + = left
  zero_below: 0.15       # |vx| below this becomes 0 (warm-up standing commands)
  yaw_ref: 0.0           # rad, relative to the initial yaw
  yaw_lead: null         # rad; if set, psi_ref is kept this far ahead of psi (turning test)

# Table I, Eq. 2-6.
reward:
  c_tau: -1.0e-4
  c_qdot: -1.0e-4
  c_orient: -0.05
  c_v: 1.0
  c_psi: -5.0
  psi_clip: 0.3
  v_ref_min: 0.15        # m/s, r_v divides by max(||v_ref||, v_ref_min) (v_ref = 0 in the warm-up)
  fall_penalty: 0.0      # added on the step that ends in a fall (paper: none)
  # Not in the paper: legged_gym's `collision` term, c_collision per body of collision_bodies
  # touching the terrain (foot spheres excluded); 0 and [] leave the paper's reward.
  # conf/contacts/legged_gym.yaml sets legged_gym's choice (+contacts=legged_gym).
  c_collision: 0.0
  collision_bodies: []
  # Not in the paper: legged_gym's `feet_air_time` term, c_feet_air_time (t_air - threshold)
  # per foot at touchdown, for commands above min_command (m/s); 0 leaves the paper's reward.
  # conf/feet_air_time/legged_gym.yaml sets legged_gym's choice (+feet_air_time=legged_gym).
  c_feet_air_time: 0.0
  feet_air_time_threshold: 0.5   # s
  feet_air_time_min_command: 0.1 # m/s
  # Not in the paper: c_base_height min(h - base_height_target, 0)^2, a cost on a base lower
  # than base_height_target (m) above the mean ground height under its four hips; 0 leaves the
  # paper's reward. conf/base_height/sinking.yaml sets it (+base_height=sinking).
  c_base_height: 0.0
  base_height_target: 0.45       # m; the nominal pose stands at ~0.44 m, the policies walk higher
  # Not in the paper: c_hip_height sum_i min(h_i - hip_height_target, 0)^2, the same cost on each
  # hip above the ground under it (h_i, m); 0 leaves the paper's reward.
  # conf/base_height/hips.yaml sets it (+base_height=hips).
  c_hip_height: 0.0
  hip_height_target: 0.45        # m
  # Not in the paper: legged_gym's `feet_stumble` term, c_feet_stumble on each step on which a
  # foot's terrain force is mostly horizontal (|F_xy| > 5 |F_z|: a foot pushing into a riser
  # face); 0 leaves the paper's reward. conf/feet_stumble/legged_gym.yaml sets it.
  c_feet_stumble: 0.0
  # Not in the paper: c_feet_clearance sum_i max(feet_clearance_target - z_i, 0) tanh(2 v_i) over
  # the feet, z_i a foot's lowest point above the terrain under it (m), v_i its horizontal speed
  # (m/s): a foot that travels low pays; 0 leaves the paper's reward.
  # conf/feet_clearance/swing.yaml sets it (+feet_clearance=swing).
  c_feet_clearance: 0.0
  feet_clearance_target: 0.1     # m

# A fall ends the episode with discount 0.
termination:
  min_base_height: 0.28  # m above the terrain under the base
  max_tilt: 1.0          # rad between the base z axis and the vertical
  contact_bodies: [base, LF_HIP, RF_HIP, LH_HIP, RH_HIP, LF_THIGH, RF_THIGH, LH_THIGH, RH_THIGH]
