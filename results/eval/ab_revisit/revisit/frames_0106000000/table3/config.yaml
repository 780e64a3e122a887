env:
  robot:
    source: bundled
    kp: 50.0
    kd: 0.2
    torque_limit: 40.0
    action_scale: 0.3
    action_clip: 3.0
    foot_condim: 3
    nominal_pose:
    - 0.0
    - 0.4
    - -0.8
    - 0.0
    - 0.4
    - -0.8
    - 0.0
    - -0.4
    - 0.8
    - 0.0
    - -0.4
    - 0.8
  sensor:
    n_rays: 11
    fov_deg: 60.0
    position:
    - 0.3
    - 0.0
    - 0.05
    max_distance: 20.0
  terrain:
    max_boxes: 32
    half_width: 2.0
    friction: 1.0
    ground_size:
    - 50.0
    - 50.0
    start_x:
    - 1.0
    - 2.0
    goal_margin: 0.5
    flat: {}
    step:
      height:
      - 0.1
      - 0.2
      platform_length: 2.0
    ramp:
      slope_deg:
      - 5.7
      - 11.3
      ramp_length: 1.5
      plateau_length: 1.0
    stairs:
      riser:
      - 0.1
      - 0.2
      tread: 0.3
      n_steps: 4
      landing_length: 1.0
    barriers:
      sizes:
      - 0.1
      - 0.15
      - 0.2
      spacing: 1.5
      shuffle: false
    ditches:
      height: 0.15
      gaps:
      - 0.05
      - 0.1
      - 0.15
      - 0.2
      - 0.3
      - 0.4
      platform_length: 0.8
      shuffle: false
    alternating_stairs:
      riser:
      - 0.1
      - 0.2
      tread:
      - 0.2
      - 0.55
      n_steps: 4
      landing_length: 1.0
      block_gap: 1.0
  num_envs: 100
  physics_dt: 0.0025
  control_dt: 0.01
  episode_length_s: 8.0
  spawn_height: 0.5
  init_noise:
    joint_pos: 0.0
    base_yaw: 0.0
  goal: end
  privileged_obs: false
  backend: mujoco
  terrain_levels: null
  runaway:
    max_speed: 50.0
    min_height: -1.0
    max_height: 20.0
  randomize:
    friction_scale:
    - 1.0
    - 1.0
    payload_kg:
    - 0.0
    - 0.0
    motor_strength:
    - 1.0
    - 1.0
    ray_pitch_deg:
    - 0.0
    - 0.0
    push_interval_s: 0.0
    push_velocity: 0.0
  task:
    terrain: flat
    vx:
    - 0.0
    - 0.7
    vy:
    - 0.0
    - 0.0
    zero_below: 0.15
    yaw_ref: 0.0
    yaw_lead: null
  reward:
    c_tau: -0.0001
    c_qdot: -0.0001
    c_orient: -0.05
    c_v: 1.0
    c_psi: -5.0
    psi_clip: 0.3
    v_ref_min: 0.15
    fall_penalty: 0.0
    c_collision: 0.0
    collision_bodies: []
    c_feet_air_time: 0.0
    feet_air_time_threshold: 0.5
    feet_air_time_min_command: 0.1
    c_base_height: 0.0
    base_height_target: 0.45
    c_hip_height: 0.0
    hip_height_target: 0.45
    c_feet_stumble: 0.0
    c_feet_clearance: 0.0
    feet_clearance_target: 0.1
  termination:
    min_base_height: 0.28
    max_tilt: 1.0
    contact_bodies:
    - base
    - LF_HIP
    - RF_HIP
    - LH_HIP
    - RH_HIP
    - LF_THIGH
    - RF_THIGH
    - LH_THIGH
    - RH_THIGH
transforms:
  ray_key: rays
  clip:
    low: 0.1
    high: 8.0
  noise:
    std: 0.0
    reclip: true
    enabled: true
  ablation:
    rays: []
    mask: null
    fill: null
    p: 0.0
    resample: episode
  scale:
    std: 0.0
  bias:
    std: 0.0
  stuck:
    p: 0.0
  spikes:
    p: 0.0
    low: 0.1
    high: 8.0
  dropout:
    p: 0.0
    fill: null
  latency:
    steps: 0
  history:
    frames: 0
    stride: 10
policy:
  kind: checkpoint
scenario: null
study:
  title: Table III. Performance over seen terrains (success rate; MSE, mean ± std
    of the error terms)
  layout: table3
  scenarios:
  - stairs_v08
  - stairs_v06
  - stairs_v04
  - ramp_v08
  - ramp_v06
  - ramp_v04
  - step_v08
  - step_v06
  - step_v04
  - flat_vx07
  - flat_vxm07
  - flat_vx05
  - flat_vxm05
  - flat_vy03
  - flat_vym03
  - flat_vx03_vy03
  - flat_vxm05_vym03
  reference: null
  grid: null
  include_base: true
  figures:
  - kind: velocities
    name: fig7_stairs_velocities
    scenarios:
    - stairs_v04
    - stairs_v06
    - stairs_v08
  - kind: joints
    name: fig8_stairs_joints
    scenarios:
    - stairs_v06
checkpoint: results/training/ab_revisit/revisit/checkpoints/frames_0106000000.pt
only: null
seed: 0
batch_envs: 60
stop_at_goal: true
init_noise:
  joint_pos: 0.05
  base_yaw: 0.05
skip_s: 1.0
out: runs/eval/line_106_table3
overwrite: false
repetitions: 60
episode_length_s: null
noise_std: null
ablate: null
vx: null
vy: null
yaw_lead: null
goal: null
terrain_params: null
plots: false
plot_opts:
  width: 1200
  height: 900
  dpi: 150
save_trajectories: true
video: false
video_opts:
  scenarios: null
  env_index: 0
  frame_every: 4
  fps: null
  width: 320
  height: 240
  distance: 3.0
  azimuth: 90.0
  elevation: -20.0
