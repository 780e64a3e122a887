"""The ray fan's geometry and the paper's design guide (Sec. II-A, Fig. 2)."""

import math

import numpy as np
import pytest

from sparsevis.envs import sensors


def test_fan_spans_the_field_of_view_from_straight_down():
    angles = sensors.fan_angles(11, math.radians(60))
    assert angles[0] == 0.0 and angles[-1] == pytest.approx(math.radians(60))
    assert np.allclose(np.diff(angles), math.radians(6))
    dirs = sensors.fan_directions(angles)
    assert np.allclose(dirs[0], [0, 0, -1])  # ray 1 points straight down
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0)
    assert np.all(dirs[:, 1] == 0)  # sagittal plane
    assert np.all(np.diff(dirs[:, 0]) > 0)  # each next ray reaches further ahead


def test_flat_ground_distance_is_h_over_cos_theta():
    angles = sensors.fan_angles(11, math.radians(60))
    d = sensors.flat_ground_distances(0.5, angles)
    assert d[0] == pytest.approx(0.5) and d[-1] == pytest.approx(1.0)  # cos 60 = 1/2


def test_design_guide_inter_ray_spacing():
    # d_12 for N = 11 over 60 degrees at h = 0.5 m: 0.5 tan 6 deg
    assert sensors.inter_ray_spacing(0.5, 0.0, math.radians(6)) == pytest.approx(0.05255, abs=1e-5)
    # d_ij = h (tan theta_j - tan theta_i)
    assert sensors.inter_ray_spacing(0.5, math.radians(30), math.radians(60)) == pytest.approx(
        0.5 * (math.sqrt(3) - 1 / math.sqrt(3))
    )


def test_design_guide_gives_eleven_rays_for_anymal():
    assert sensors.min_rays_for_foot(0.5, 0.055, math.radians(60)) == 11
    # N = 10 would leave a 5.8 cm gap, larger than the 5.5 cm foot
    assert sensors.inter_ray_spacing(0.5, 0.0, math.radians(60) / 9) > 0.055


@pytest.mark.parametrize("n, fov", [(1, 1.0), (0, 1.0), (11, 0.0), (11, -0.5), (11, 2.0)])
def test_bad_fan_raises(n, fov):
    with pytest.raises(ValueError, match="n_rays|fov"):
        sensors.fan_angles(n, fov)
