"""The scenario and study schemas' relations (sparsevis/schema/scenario.py): a goal the
terrain has, no ray ablated twice, grid keys that are scenario keys, a reference for (and
only for) layout table4; refused by the loaders naming each key and value."""

from __future__ import annotations

import pytest

from sparsevis.evaluation.scenarios import EvaluationError, _load_yaml, scenario_from_mapping, study_from_mapping


def _scenario(**change) -> dict:
    return {**_load_yaml("scenario", "stairs_v06"), **change}


@pytest.mark.parametrize(
    "change, message",
    [
        (
            {"goal": "first_block"},
            "scenario.s.goal='first_block' exists only on terrain alternating_stairs, not scenario.s.terrain='stairs'",
        ),
        ({"ablate": [8, 9, 8]}, "scenario.s.ablate=[8, 9, 8] lists a ray twice"),
        ({"terrain": "lava"}, "scenario.s.terrain='lava' must be one of ['flat', 'step', 'ramp', 'stairs', "),
    ],
)
def test_a_scenario_relation_is_refused(change, message):
    with pytest.raises(EvaluationError) as err:
        scenario_from_mapping("s", _scenario(**change))
    assert str(err.value).startswith(message)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"scenarios": []}, "study.t.scenarios=[] must list at least one scenario"),
        (
            {"grid": {"label": ["a"], "noise_std": [0.1]}},
            "study.t.grid={'label': ['a'], 'noise_std': [0.1]} varies ['label'], not scenario keys; allowed: "
            "['terrain', 'vx', 'vy', 'yaw_lead', 'goal', 'noise_std', 'ablate', 'repetitions', "
            "'episode_length_s', 'terrain_params', 'sensor_faults', 'dynamics']",
        ),
        (
            {"reference": "stairs_v06"},
            "study.t.reference='stairs_v06' is used by layout table4 only, not study.t.layout='table3'",
        ),
        (
            {"layout": "table4"},
            "study.t.layout='table4' needs a reference scenario (study.t.reference), the one every row is a ratio to",
        ),
    ],
)
def test_a_study_relation_is_refused(change, message):
    with pytest.raises(EvaluationError) as err:
        study_from_mapping("t", {**_load_yaml("study", "table3"), **change})
    assert str(err.value) == message
