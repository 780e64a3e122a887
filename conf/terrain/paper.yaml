# Terrain generators (sparsevis/envs/terrain/), mounted at env.terrain.
# Paper: Sec. II-C-3 (training terrains) and Sec. III (unseen terrains).
# World frame: +x forward, +z up, ground plane z = 0, robot spawns at (0, 0) facing +x.
# Units: metres; ramp slopes in degrees. A [low, high] pair is sampled uniformly once
# per episode; one number instead fixes the value.
# This file is the single source of truth: the schema's defaults (sparsevis/schema/terrain.py,
# sparsevis.envs.terrain.DEFAULT_CONFIG) repeat it only as the fallback (tests/envs/test_terrain.py
# pins them equal).

max_boxes: 32            # geom pool of the arena; worst case here: alternating_stairs, 14
half_width: 2.0          # lateral half-extent of every box
friction: 1.0            # sliding friction of ground and boxes (feet have priority 1, their own 0.8 wins)
ground_size: [50.0, 50.0]  # plane half-size (x, y); rays miss the plane beyond it
start_x: [1.0, 2.0]      # x of the first obstacle edge
goal_margin: 0.5         # goal x = end of course (or first block) + this

flat: {}                 # no boxes; goal "end" = -inf: success = not falling

step:                    # climb onto a platform, walk it, step down
  height: [0.10, 0.20]
  platform_length: 2.0

ramp:                    # up-ramp, plateau, down-ramp
  slope_deg: [5.7, 11.3]
  ramp_length: 1.5       # horizontal length of each incline
  plateau_length: 1.0

stairs:                  # n_steps risers up, a landing on the n-th, n_steps risers down
  riser: [0.10, 0.20]    # one riser height per episode
  tread: 0.30
  n_steps: 4
  landing_length: 1.0

barriers:                # unseen: square sections lying across the path (height = x-length)
  sizes: [0.10, 0.15, 0.20]
  spacing: 1.5           # flat ground between one barrier's back face and the next's front
  shuffle: false         # true: order drawn per episode

ditches:                 # unseen: step up onto 0.15 m platforms separated by ditches to z = 0
  height: 0.15
  gaps: [0.05, 0.10, 0.15, 0.20, 0.30, 0.40]
  platform_length: 0.8
  shuffle: false

alternating_stairs:      # unseen: two blocks, each n_steps up, a landing, n_steps down
  riser: [0.10, 0.20]    # one riser height per episode
  tread: [0.20, 0.55]    # drawn per tread (the landings use landing_length)
  n_steps: 4
  landing_length: 1.0
  block_gap: 1.0         # flat ground between the blocks
