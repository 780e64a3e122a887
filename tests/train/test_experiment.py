"""``+experiment=stairs`` (conf/experiment/stairs.yaml) is the stairs line's recipe: composed,
it equals the config the committed line trains with, but for where the run lives, its budget,
what it started from and how it records itself."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

from sparsevis.config import compose, to_container
from sparsevis.run_config import _leaves

REPO = Path(__file__).resolve().parents[2]
LINE = REPO / "results" / "training" / "ab_revisit" / "revisit" / "config.yaml"
#: Not the recipe: the run's place, budget, start, recording and processes.
BOOKKEEPING = ("run_dir", "init_from", "fork_from", "total_frames", "max_hours", "checkpoint_every", "snapshot_every")
BOOKKEEPING += ("progress", "collector.workers")


def test_the_named_recipe_is_the_lines_config():
    recipe = _leaves(to_container(compose("train", ["+experiment=stairs"])))
    line = _leaves(to_container(OmegaConf.load(LINE)))
    default = _leaves(to_container(compose("train")))
    # a key added since the line started (algo.symmetry, the sensor faults, the stumble cost, ...)
    # is in the recipe at its default: the line trains without it
    added = {key for key in set(recipe) - set(line) if recipe[key] == default.get(key)}
    differ = {
        key: (recipe.get(key), line.get(key))
        for key in set(recipe) | set(line)
        if recipe.get(key) != line.get(key) and key not in BOOKKEEPING and key not in added
    }
    assert differ == {}
    assert {"algo.symmetry", "env.reward.c_feet_stumble", "transforms.dropout.p"} <= added
    assert recipe["algo.symmetry"] == "none"  # the line's: the paper's PPO
    assert recipe["env.reward.c_feet_stumble"] == 0.0  # added since; the line trains without it
    assert recipe["init_from"] == "anymal_b_delta"  # a new user's start: the shipped policy
