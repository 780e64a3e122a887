"""Facts about the terrain generators and the box-pool arena (sparsevis/envs/terrain/)."""

import copy
import dataclasses
import math
import pathlib

import mujoco
import numpy as np
import pytest
import yaml
from dm_control import mjcf
from omegaconf import OmegaConf

from sparsevis.envs import terrain as T

PAPER_YAML = pathlib.Path(__file__).resolve().parents[2] / "conf" / "terrain" / "paper.yaml"
EPS = 1e-4  # m, offset from an edge when probing either side of it


def paper_cfg():
    return yaml.safe_load(PAPER_YAML.read_text())


def spec_of(kind, seed=0, **overrides):
    cfg = paper_cfg()
    cfg[kind] = {**(cfg[kind] or {}), **overrides}
    return T.generate_terrain_from_config(kind, np.random.default_rng(seed), cfg)


def edges(spec, step=1e-4, jump=1e-6):
    """(x, height before, height after) at every jump of the surface along y = 0."""
    x = np.arange(0.0, spec.obstacle_x_range[1] + 0.5, step)
    h = spec.height_at(x)
    at = np.flatnonzero(np.abs(np.diff(h)) > jump)
    return [(x[i] + step / 2, h[i], h[i + 1]) for i in at]


# ------------------------------------------------------------------ config


def test_yaml_is_the_default_config_and_validates():
    cfg = paper_cfg()
    assert cfg == T.DEFAULT_CONFIG
    typed = T.validate_terrain_config(cfg)  # the config as the schema's dataclasses
    assert typed == T.terrain_config(cfg) and dataclasses.asdict(typed) == cfg
    assert typed.stairs.riser == [0.10, 0.20] and typed.stairs.worst_case() == (7, 2.8)
    assert typed.ramp.slope_deg == [5.7, 11.3]
    assert set(cfg) == {
        *T.TERRAIN_KINDS,
        "max_boxes",
        "half_width",
        "friction",
        "ground_size",
        "start_x",
        "goal_margin",
    }
    # As Hydra mounts it (DictConfig / ListConfig), it resolves to the same values.
    assert T.validate_terrain_config(OmegaConf.load(PAPER_YAML)) == typed


def test_kind_lists_split_training_and_unseen():
    assert T.TRAINING_TERRAINS == ("flat", "step", "ramp", "stairs")
    assert T.UNSEEN_TERRAINS == ("barriers", "ditches", "alternating_stairs")
    assert T.TRAINING_TERRAINS + T.UNSEEN_TERRAINS == T.TERRAIN_KINDS


def test_pool_needed_per_kind_fits_default_pool():
    need = T.max_boxes_needed(paper_cfg())
    assert need == {"flat": 0, "step": 1, "ramp": 3, "stairs": 7, "barriers": 3, "ditches": 7, "alternating_stairs": 14}
    # The worst case is what generation actually uses.
    for kind, n in need.items():
        assert len(spec_of(kind, seed=3).boxes) == n
    assert max(need.values()) <= paper_cfg()["max_boxes"]


# ------------------------------------------------------------ generators


def test_flat_has_no_boxes_and_no_course_goal():
    spec = spec_of("flat")
    assert spec.boxes == () and spec.params == {}
    assert spec.goals == {"end": -math.inf}
    assert np.all(spec.height_at(np.linspace(-5, 5, 11), 0.3) == 0.0)


@pytest.mark.parametrize("kind", T.TERRAIN_KINDS[1:])
def test_first_obstacle_edge_is_at_sampled_start_x(kind):
    for seed in range(3):
        spec = spec_of(kind, seed)
        assert 1.0 <= spec.start_x <= 2.0
        assert spec.obstacle_x_range[0] == pytest.approx(spec.start_x, abs=1e-12)
        assert spec.height_at(spec.start_x - EPS) == 0.0
        assert spec.height_at(spec.start_x + 0.05) > 0.0
        # Goal "end" is the last box edge plus the 0.5 m margin; the ground is bare there.
        assert spec.goals["end"] == pytest.approx(spec.obstacle_x_range[1] + 0.5)
        assert spec.height_at(spec.obstacle_x_range[1] + EPS) == 0.0


def test_step_height_and_platform_length():
    heights = []
    for seed in range(5):
        spec = spec_of("step", seed)
        h = spec.params["height"]
        heights.append(h)
        assert 0.10 <= h <= 0.20
        (x_up, lo_up, hi_up), (x_down, hi_down, lo_down) = edges(spec)
        assert (lo_up, lo_down) == (0.0, 0.0)
        assert hi_up == pytest.approx(h) and hi_down == pytest.approx(h)
        assert x_down - x_up == pytest.approx(2.0, abs=2e-4)
    assert len(set(heights)) == 5


def test_ramp_slope_plateau_and_no_edge_above_surface():
    for seed in range(4):
        spec = spec_of("ramp", seed)
        slope = math.radians(spec.params["slope_deg"])
        assert 5.7 <= spec.params["slope_deg"] <= 11.3
        x0, length, plateau = spec.start_x, 1.5, 1.0
        top = length * math.tan(slope)
        assert spec.params["height"] == pytest.approx(top)
        up = np.linspace(x0 + 0.1, x0 + length - 0.1, 9)
        down = up + length + plateau
        d = 1e-3
        assert np.allclose((spec.height_at(up + d) - spec.height_at(up - d)) / (2 * d), math.tan(slope))
        assert np.allclose((spec.height_at(down + d) - spec.height_at(down - d)) / (2 * d), -math.tan(slope))
        assert np.allclose(spec.height_at(np.linspace(x0 + length, x0 + length + plateau, 7)), top)
        # The surface is exactly the incline: nothing pokes above it anywhere.
        x = np.linspace(x0 - 0.5, x0 + 2 * length + plateau + 0.5, 4001)
        expected = np.clip(np.minimum(x - x0, x0 + 2 * length + plateau - x) * math.tan(slope), 0, top)
        assert np.allclose(spec.height_at(x), expected, atol=1e-9)


def test_stairs_risers_are_multiples_and_treads_are_30cm():
    risers = []
    for seed in range(5):
        spec = spec_of("stairs", seed)
        r = spec.params["riser"]
        risers.append(r)
        assert 0.10 <= r <= 0.20
        found = edges(spec)
        assert len(found) == 8  # 4 risers up, 4 down
        xs = np.array([e[0] for e in found])
        after = np.array([e[2] for e in found])
        assert np.allclose(after, r * np.array([1, 2, 3, 4, 3, 2, 1, 0]))
        assert np.allclose(np.diff(xs[:4]), 0.30, atol=2e-4)  # treads up
        assert np.allclose(np.diff(xs[4:]), 0.30, atol=2e-4)  # treads down
        assert xs[4] - xs[3] == pytest.approx(1.0, abs=2e-4)  # landing on the 4th riser
        # Each step is a column standing on the floor: solid under every tread.
        for box in spec.boxes:
            assert box.center[2] - box.half_size[2] == pytest.approx(0.0, abs=1e-12)
    assert len(set(risers)) == 5


def test_barriers_are_square_sections_in_configured_order():
    spec = spec_of("barriers")
    found = edges(spec)
    assert len(found) == 6
    for k, size in enumerate((0.10, 0.15, 0.20)):
        (x_in, _, h), (x_out, h_top, _) = found[2 * k], found[2 * k + 1]
        assert h == pytest.approx(size) and h_top == pytest.approx(size)
        assert x_out - x_in == pytest.approx(size, abs=2e-4)  # x-extent = height
        if k:
            assert x_in - found[2 * k - 1][0] == pytest.approx(1.5, abs=2e-4)  # spacing
    shuffled = {tuple(b.half_size[2] * 2 for b in spec_of("barriers", s, shuffle=True).boxes) for s in range(8)}
    assert len(shuffled) > 1
    assert all(sorted(order) == pytest.approx([0.10, 0.15, 0.20]) for order in shuffled)


def test_ditch_gaps_reach_the_ground_between_15cm_platforms():
    spec = spec_of("ditches")
    gaps = (0.05, 0.10, 0.15, 0.20, 0.30, 0.40)
    x = spec.start_x
    assert spec.height_at(x - EPS) == 0.0  # step up onto the first platform
    for gap in gaps + (None,):
        platform = np.linspace(x + EPS, x + 0.8 - EPS, 9)
        assert np.allclose(spec.height_at(platform), 0.15)
        x += 0.8
        if gap is None:
            break
        ditch = np.linspace(x + EPS, x + gap - EPS, 9)
        assert np.all(spec.height_at(ditch) == 0.0)
        x += gap
    assert spec.height_at(x + EPS) == 0.0  # and down at the end
    assert spec.goals["end"] == pytest.approx(x + 0.5)


def test_alternating_stairs_two_blocks_of_varying_treads():
    spec = spec_of("alternating_stairs", seed=1)
    r = spec.params["riser"]
    assert 0.10 <= r <= 0.20
    found = edges(spec)
    assert len(found) == 16  # two blocks of 4 up, 4 down
    xs = np.array([e[0] for e in found])
    after = np.array([e[2] for e in found])
    assert np.allclose(after, r * np.array([1, 2, 3, 4, 3, 2, 1, 0] * 2))
    treads = np.concatenate([np.diff(xs[b : b + 4]) for b in (0, 4, 8, 12)])
    assert np.all((treads > 0.20 - 2e-4) & (treads < 0.55 + 2e-4))
    assert treads.std() > 0.02  # they vary from step to step
    assert spec.params["tread_min"] == pytest.approx(treads.min(), abs=2e-4)
    assert spec.params["tread_max"] == pytest.approx(treads.max(), abs=2e-4)
    assert xs[8] - xs[7] == pytest.approx(1.0, abs=2e-4)  # flat gap between the blocks
    assert spec.goals["first_block"] == pytest.approx(xs[7] + 0.5, abs=2e-4)
    assert spec.goals["end"] == pytest.approx(xs[15] + 0.5, abs=2e-4)


def test_height_at_broadcasts_and_respects_half_width():
    spec = spec_of("step", platform_length=2.0)
    x = np.full((2, 3), spec.start_x + 1.0)
    assert spec.height_at(x, np.array([0.0, 1.9, 2.1])).tolist() == [[spec.params["height"]] * 2 + [0.0]] * 2
    assert spec.height_at(spec.start_x + 1.0).shape == ()


def test_same_seed_same_spec_and_different_seeds_differ():
    for kind in T.TERRAIN_KINDS:
        a = spec_of(kind, seed=7)
        assert a == spec_of(kind, seed=7)
        b = spec_of(kind, seed=8)
        assert a.start_x != b.start_x
        if kind in ("step", "ramp", "stairs", "alternating_stairs"):
            assert a.params != b.params and a.boxes != b.boxes
    legacy = T.generate_terrain("stairs", np.random.RandomState(0))
    assert legacy == T.generate_terrain("stairs", np.random.RandomState(0))


# ------------------------------------------------------------ validation


SPAN = r"a number or a \[low, high\] pair with low <= high, each in \(0, 0\.5\] m$"


def _with(path, value):
    cfg = copy.deepcopy(T.DEFAULT_CONFIG)
    node = cfg
    *parents, leaf = path
    for key in parents:
        node = node[key]
    node[leaf] = value
    return cfg


@pytest.mark.parametrize(
    "cfg, match",
    [
        ({**T.DEFAULT_CONFIG, "stair": {}}, r"unknown key 'stair' \(did you mean 'stairs'\?\)"),
        (_with(("stairs", "tred"), 0.3), r"^env\.terrain\.stairs: unknown key 'tred' \(did you mean 'tread'\?\)"),
        (_with(("stairs", "riser"), [0.2, 0.1]), rf"^env\.terrain\.stairs\.riser=\[0\.2, 0\.1\] must be {SPAN}"),
        (_with(("stairs", "riser"), [0.1, 0.6]), rf"^env\.terrain\.stairs\.riser=\[0\.1, 0\.6\] must be {SPAN}"),
        (_with(("step", "height"), 0.0), rf"^env\.terrain\.step\.height=0\.0 must be {SPAN}"),
        (
            _with(("barriers", "sizes"), [0.1, -0.15]),
            r"^env\.terrain\.barriers\.sizes=\[0\.1, -0\.15\] must be a list of numbers \(at least 1\), "
            r"each in \(0, 0\.5\] m$",
        ),
        (_with(("ditches", "platform_length"), -0.8), r"^env\.terrain\.ditches\.platform_length=-0\.8 must be > 0 m$"),
        (
            _with(("ramp", "slope_deg"), [11.3, 5.7]),
            r"^env\.terrain\.ramp\.slope_deg=\[11\.3, 5\.7\] must be .* low <= high, each in \(0, 45\] deg$",
        ),
        (_with(("start_x",), [2.0, 1.0]), r"^env\.terrain\.start_x=\[2\.0, 1\.0\] must be .* each >= 0 m$"),
        (_with(("stairs", "n_steps"), 2.5), r"^env\.terrain\.stairs\.n_steps=2\.5 must be an integer >= 1$"),
        (_with(("max_boxes",), 10), r"alternating_stairs: needs up to 14 boxes but env\.terrain\.max_boxes = 10"),
        (_with(("ground_size",), [8.0, 50.0]), r"^env\.terrain\.ground_size: x half-size 8\.0 m is too short"),
        (
            _with(("ditches", "shuffle"), "yes"),
            r"^env\.terrain\.ditches\.shuffle='yes' must be one of \[False, True\]$",
        ),
    ],
)
def test_validation_names_the_bad_value(cfg, match):
    with pytest.raises(ValueError, match=match):
        T.validate_terrain_config(cfg)


def test_unknown_kind_lists_allowed_kinds():
    with pytest.raises(
        ValueError,
        match=r"unknown terrain kind 'stairz'; allowed kinds: flat, step, ramp, "
        r"stairs, barriers, ditches, alternating_stairs",
    ):
        T.generate_terrain("stairz", np.random.default_rng(0), {})


def test_generation_rejects_bad_params_too():
    with pytest.raises(ValueError, match=rf"^env\.terrain\.step\.height=\[0\.3, 0\.2\] must be {SPAN}"):
        T.generate_terrain("step", np.random.default_rng(0), {"height": [0.3, 0.2]})


# ------------------------------------------------------------------ arena


@pytest.fixture(scope="module")
def arena_physics():
    arena = T.TerrainArena(max_boxes=16)
    ball = arena.mjcf_model.worldbody.add("body", name="ball", pos=[-3.0, 0.0, 1.0])
    ball.add("freejoint", name="ball_free")
    ball.add("geom", name="ball", type="sphere", size=[0.05])
    return arena, mjcf.Physics.from_mjcf_model(arena.mjcf_model)


def ray_heights(physics, xs, y=0.3):
    """Surface height under each x from a ray cast straight down from z = 2 m."""
    geomid = np.zeros(1, np.int32)
    dist = [
        mujoco.mj_ray(
            physics.model.ptr, physics.data.ptr, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid
        )
        for x in xs
    ]
    return 2.0 - np.array(dist)


def probe_xs(spec):
    """x positions along the course, kept 5 mm off every box edge (rays on an edge are ambiguous)."""
    xs = np.linspace(spec.start_x - 0.5, spec.obstacle_x_range[1] + 0.5, 211)
    box_edges = np.concatenate([b.corners_xz()[:, 0] for b in spec.boxes])
    return xs[np.min(np.abs(xs[:, None] - box_edges[None]), axis=1) > 5e-3]


def test_arena_has_ground_and_named_pool(arena_physics):
    arena, physics = arena_physics
    names = [physics.model.id2name(i, "geom") for i in physics.bind(arena.box_geoms).element_id]
    assert names == [f"terrain_box_{k}" for k in range(16)]
    assert arena.max_boxes == 16 and len(arena.ground_geoms) == 17
    assert physics.bind(arena.ground_geom).type == mujoco.mjtGeom.mjGEOM_PLANE


def test_rays_see_height_at_and_second_spec_moves_pool_without_recompile(arena_physics):
    arena, physics = arena_physics
    model_ptr = physics.model.ptr
    first = spec_of("ramp", seed=2)
    arena.apply(physics, first)
    xs = probe_xs(first)
    assert np.allclose(ray_heights(physics, xs), first.height_at(xs, 0.3), atol=1e-3)  # before forward
    physics.forward()
    assert np.allclose(ray_heights(physics, xs), first.height_at(xs, 0.3), atol=1e-3)
    second = spec_of("stairs", seed=5)
    arena.apply(physics, second)
    physics.forward()
    assert physics.model.ptr is model_ptr and arena.spec is second
    xs2 = probe_xs(second)
    assert np.allclose(ray_heights(physics, xs2), second.height_at(xs2, 0.3), atol=1e-3)
    # The ramp is gone: where its plateau stood beyond the stairs there is bare ground.
    gone = np.array([x for x in xs if x > second.obstacle_x_range[1] + 5e-3 and first.height_at(x) > 0.01])
    assert gone.size and np.allclose(ray_heights(physics, gone), 0.0, atol=1e-9)


@pytest.mark.parametrize("kind", T.TERRAIN_KINDS)
def test_rays_agree_with_height_at_for_every_kind(arena_physics, kind):
    arena, physics = arena_physics
    spec = spec_of(kind, seed=11)
    arena.apply(physics, spec)
    physics.forward()
    xs = probe_xs(spec) if spec.boxes else np.linspace(-1, 3, 9)
    assert np.allclose(ray_heights(physics, xs), spec.height_at(xs, 0.3), atol=1e-3)
    model = physics.model.ptr
    ids = physics.bind(arena.box_geoms).element_id
    unused = ids[len(spec.boxes) :]
    assert np.all(model.geom_pos[unused, 0] == -100.0) and np.all(model.geom_pos[unused, 2] == -10.0)
    assert np.allclose(model.geom_rbound[ids], np.linalg.norm(model.geom_size[ids], axis=1))
    assert np.array_equal(model.geom_aabb[ids, 3:], model.geom_size[ids])


def test_refit_reproduces_the_compiled_world_bvh():
    physics = mjcf.Physics.from_mjcf_model(T.TerrainArena(max_boxes=8).mjcf_model)
    compiled = physics.model.ptr.bvh_aabb.copy()
    T._refit_body_bvh(physics.model.ptr, 0)
    assert np.allclose(physics.model.ptr.bvh_aabb, compiled, rtol=0, atol=1e-9)


def test_ball_lands_on_moved_boxes(arena_physics):
    """Contacts use the refitted BVH: a stale one lets the ball fall through to z = 0."""
    arena, physics = arena_physics
    free = physics.bind(arena.mjcf_model.find("joint", "ball_free"))
    for kind, x_of in (("step", lambda s: s.start_x + 1.0), ("stairs", lambda s: s.start_x + 0.15)):
        spec = spec_of(kind, seed=4)
        arena.apply(physics, spec)
        physics.reset()
        with physics.reset_context():
            free.qpos[:3] = [x_of(spec), 0.0, 0.6]
        for _ in range(500):
            physics.step()
        surface = float(spec.height_at(x_of(spec)))
        assert surface > 0.09
        assert free.qpos[2] == pytest.approx(surface + 0.05, abs=2e-3)


def test_apply_refuses_more_boxes_than_the_pool(arena_physics):
    arena, physics = arena_physics
    too_long = spec_of("alternating_stairs")  # 14 boxes
    small = T.TerrainArena(max_boxes=8)
    small_physics = mjcf.Physics.from_mjcf_model(small.mjcf_model)
    with pytest.raises(ValueError, match=r"'alternating_stairs' has 14 boxes but .* max_boxes = 8"):
        small.apply(small_physics, too_long)
    arena.apply(physics, too_long)  # the 16-box pool holds it
    assert T.TerrainArena.from_config(paper_cfg()).max_boxes == 32
