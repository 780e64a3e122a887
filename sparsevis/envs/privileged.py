"""Privileged terrain features for an asymmetric critic (not the paper's; issue 13).

The policy sees only proprioception and the 11 rays, which never see under the hind legs. A
critic that knows the terrain around the robot can tell a good step-up from a stumble that
the rays cannot explain, which is the usual fix for a value function that cannot see
(legged_gym's rough-terrain critic reads 187 height points; teacher-student and asymmetric
actor-critic setups do the same). The policy's inputs do not change, so a trained policy
still runs on the paper's sensors alone.

Features, all in metres, of one robot:

====================  ======================================================================
``SCAN_X`` heights    terrain height minus base height at ``SCAN_X`` ahead of the base along
                      its heading (negative on flat ground: -base height)
foot clearances (4)   each foot sphere's lowest point above the terrain under its centre
obstacle height (1)   this episode's riser or step height (0 on terrains without one)
====================  ======================================================================
"""

from __future__ import annotations

import math

import numpy as np

from sparsevis.envs.terrain import TerrainSpec

#: Scan points along the base heading (m from the base): 0.6 m behind (the hind feet) to
#: 1.2 m ahead (beyond the rays' ~0.9 m reach on flat ground), every 0.15 m.
SCAN_X = np.round(np.arange(-0.6, 1.2 + 1e-9, 0.15), 6)
N_FEET = 4
PRIVILEGED_DIM = len(SCAN_X) + N_FEET + 1


def privileged_features(
    terrain: TerrainSpec, base_pos, yaw: float, foot_pos, foot_radius: float, obstacle_height: float
) -> np.ndarray:
    """The ``PRIVILEGED_DIM`` features of one robot (module docstring), float64.

    ``base_pos`` (3,) and ``foot_pos`` (4, 3): world positions (m) of the base and of the foot
    sphere centres; ``yaw`` (rad) the base heading; ``obstacle_height`` NaN for none.
    """
    base_pos, foot_pos = np.asarray(base_pos, dtype=float), np.asarray(foot_pos, dtype=float)
    x = base_pos[0] + math.cos(yaw) * SCAN_X
    y = base_pos[1] + math.sin(yaw) * SCAN_X
    scan = terrain.height_at(x, y) - base_pos[2]
    clearance = foot_pos[:, 2] - foot_radius - terrain.height_at(foot_pos[:, 0], foot_pos[:, 1])
    obstacle = 0.0 if math.isnan(obstacle_height) else obstacle_height
    return np.concatenate([scan, clearance, [obstacle]])
