"""Scenarios and studies: what one evaluation run fixes, read from ``conf/``.

A *scenario* (``conf/scenario/<name>.yaml``) fixes one test condition of the paper:
terrain, command, sensor noise, ray ablation, episode length and number of repetitions.
Its keys (all required; ``SCENARIO_KEYS``)::

    label: "Stairs, vx = 0.6, vy = 0"   # row label in the tables
    terrain: stairs                      # a kind of sparsevis.envs.terrain.TERRAIN_KINDS
    vx: 0.6                              # m/s, fixed forward command (heading frame)
    vy: 0.0                              # m/s, fixed lateral command (+ = left)
    yaw_lead: null                       # rad: psi_ref kept this far ahead of psi (turning)
    goal: end                            # "end" | "first_block" (alternating stairs)
    noise_std: 0.0                       # m, Gaussian ray noise sigma_n (Table IV, V)
    ablate: []                           # 1-based ray numbers forced to the fill value
    repetitions: 60                      # episodes (the paper: 60 per task)
    episode_length_s: 14.0               # s, time limit: course length / speed + margin
    terrain_params: {riser: [0.10, 0.20]}  # merged over env.terrain.<terrain>

They are *overrides* of the env and sensor-pipeline configs a policy was trained with
(``env_config`` and ``transforms_config`` apply them); every other env value (robot,
reward, termination, terrain settings) stays the checkpoint's. The command is fixed
(``vx = [vx, vx]``, ``zero_below = 0``), the reference yaw is the initial yaw unless
``yaw_lead`` is set, and the ablation is deterministic (``p = 0``).

A *study* (``conf/study/<name>.yaml``) is a list of scenarios and the table they fill::

    title: "..."                 # caption of the Markdown table
    layout: table3               # table3 | table4 | table5 | ablation | turning
    scenarios: [stairs_v08, ...] # rows, in order
    reference: null              # table4: the scenario every row is a ratio to (also run)
    grid: {}                     # optional: {key: [values]}, each scenario x each value
    include_base: true           # with a grid: also run the scenarios themselves
    figures: []                  # optional: [{kind: velocities|joints, name, scenarios}]

A grid expands combinatorially (the ablation study: every seen-terrain scenario x every
ablated ray set); expanded scenarios are named ``<base>_<key><value>``, e.g.
``stairs_v06_ablate8-11`` or, for ``noise_std``, ``stairs_v06_noise003`` (Table IV).
"""

from __future__ import annotations

import copy
import itertools
import os
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

from sparsevis.config import load_yaml
from sparsevis.schema import ScenarioConfig, StudyConfig, checked, typed
from sparsevis.schema.env import NO_RANDOMIZATION
from sparsevis.schema.options import group_dir, group_options
from sparsevis.schema.scenario import FIGURE_KINDS, LAYOUTS, FigureConfig  # noqa: F401 - FIGURE_KINDS re-exported

__all__ = [
    "SCENARIO_KEYS",
    "LAYOUTS",
    "Scenario",
    "Study",
    "EvaluationError",
    "available_scenarios",
    "available_studies",
    "load_scenario",
    "load_study",
    "study_from_mapping",
    "study_from_config",
    "single_study",
    "scenario_from_mapping",
    "scenario_from_config",
    "env_config",
    "transforms_config",
    "ablate_tag",
]

SCENARIO_KEYS = (
    "label",
    "terrain",
    "vx",
    "vy",
    "yaw_lead",
    "goal",
    "noise_std",
    "ablate",
    "repetitions",
    "episode_length_s",
    "terrain_params",
    "sensor_faults",
    "dynamics",
)


class EvaluationError(ValueError):
    """A user error found before any simulation: bad name, config, checkpoint or output."""


@dataclass(frozen=True)
class Scenario:
    """One test condition (see module docstring). ``base``/``variant``: grid provenance."""

    name: str
    label: str
    terrain: str
    vx: float
    vy: float
    yaw_lead: float | None
    goal: str
    noise_std: float
    ablate: tuple[int, ...]
    repetitions: int
    episode_length_s: float
    terrain_params: Mapping[str, Any] = field(default_factory=dict)
    sensor_faults: Mapping[str, Any] = field(default_factory=dict)
    dynamics: Mapping[str, Any] = field(default_factory=dict)
    base: str | None = None
    variant: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in ("name", *SCENARIO_KEYS)}
        d["ablate"] = list(self.ablate)
        d["terrain_params"] = copy.deepcopy(dict(self.terrain_params))
        d["sensor_faults"] = copy.deepcopy(dict(self.sensor_faults))
        d["dynamics"] = copy.deepcopy(dict(self.dynamics))
        return d

    def with_overrides(self, **overrides: Any) -> "Scenario":
        """A copy with some scenario keys replaced (``None`` values are ignored)."""
        overrides = {k: v for k, v in overrides.items() if v is not None}
        if not overrides:
            return self
        merged = self.as_dict()
        name = merged.pop("name")
        for key, value in overrides.items():  # a key not of SCENARIO_KEYS: the schema's refusal
            if key == "terrain_params":
                value = {**merged["terrain_params"], **value}
            merged[key] = value
        new = scenario_from_mapping(name, merged)
        return replace(new, base=self.base, variant=self.variant)


@dataclass(frozen=True)
class Study:
    name: str
    title: str
    layout: str
    scenarios: tuple[Scenario, ...]  # every scenario run, reference included
    rows: tuple[str, ...]  # names shown as table rows, in order
    reference: str | None = None
    figures: tuple[FigureConfig, ...] = ()

    def scenario(self, name: str) -> Scenario:
        for s in self.scenarios:
            if s.name == name:
                return s
        raise KeyError(name)


# ------------------------------------------------------------------------------ loading


def available_scenarios() -> list[str]:
    """Names of ``conf/scenario/*.yaml``."""
    return group_options("scenario")


def available_studies() -> list[str]:
    """Names of ``conf/study/*.yaml``."""
    return group_options("study")


def _load_yaml(group: str, name: str) -> dict:
    names = group_options(group)
    if name not in names:
        raise EvaluationError(f"unknown {group} {name!r}; allowed: {', '.join(names)}")
    data = load_yaml(os.path.join(group_dir(group), f"{name}.yaml"))
    if not isinstance(data, dict):
        raise EvaluationError(f"conf/{group}/{name}.yaml must hold a mapping")
    data.pop("defaults", None)  # names the file's schema (sparsevis/schema/scenario.py), for Hydra
    return data


def _checked(schema: type, data: Any, where: str, check: Any = typed) -> Any:
    """``data`` over its schema (``sparsevis.schema.ScenarioConfig`` / ``StudyConfig``: unknown,
    missing and mistyped keys) with every number finite, as the schema's dataclass (``check``:
    ``typed``, or ``checked`` for plain containers), or ``EvaluationError`` naming the key."""
    try:
        return check(schema, data, where)  # an inf or nan first (check_finite)
    except ValueError as err:
        raise EvaluationError(str(err)) from None


def scenario_from_mapping(name: str, data: Mapping[str, Any]) -> Scenario:
    """Validate a scenario mapping (all of ``SCENARIO_KEYS``, nothing else, each in its range,
    a goal the terrain has, no ray ablated twice: the schema and its rules)."""
    data = dict(data)
    if isinstance(data.get("ablate"), int) and not isinstance(data["ablate"], bool):
        data["ablate"] = [data["ablate"]]  # one ray
    return scenario_from_config(name, _checked(ScenarioConfig, data, f"scenario.{name}"))


def scenario_from_config(name: str, cfg: ScenarioConfig) -> Scenario:
    """The scenario ``name`` of a checked ``ScenarioConfig``."""
    return Scenario(
        name=name,
        label=str(cfg.label),
        terrain=cfg.terrain,
        vx=cfg.vx,
        vy=cfg.vy,
        yaw_lead=cfg.yaw_lead,
        goal=cfg.goal,
        noise_std=cfg.noise_std,
        ablate=tuple(sorted(cfg.ablate)),
        repetitions=cfg.repetitions,
        episode_length_s=cfg.episode_length_s,
        terrain_params=copy.deepcopy(dict(cfg.terrain_params)),
        sensor_faults=copy.deepcopy(dict(cfg.sensor_faults)),
        dynamics=copy.deepcopy(dict(cfg.dynamics)),
    )


def load_scenario(name: str) -> Scenario:
    """The scenario ``conf/scenario/<name>.yaml`` (``EvaluationError`` naming the allowed ones)."""
    return scenario_from_mapping(name, _load_yaml("scenario", name))


def ablate_tag(rays: Sequence[int]) -> str:
    """``[8, 9, 10, 11]`` -> ``"8-11"``, ``[3]`` -> ``"3"``, ``[1, 3]`` -> ``"1+3"``, ``[]`` -> ``"none"``."""
    rays = sorted(int(r) for r in rays)
    if not rays:
        return "none"
    if len(rays) > 2 and rays == list(range(rays[0], rays[-1] + 1)):
        return f"{rays[0]}-{rays[-1]}"
    return "+".join(str(r) for r in rays)


def _number_tag(x: Any) -> str:
    return f"{x:g}".replace(".", "p").replace("-", "m") if isinstance(x, (int, float)) else str(x)


def _range_tag(v: Any) -> str:
    """``[0.5, 0.5]`` -> ``"0p5"``, ``[0.5, 1.0]`` -> ``"0p5-1"``, ``2.0`` -> ``"2"``."""
    return range_text(v, _number_tag)


def range_text(v: Any, number=lambda x: f"{x:g}") -> str:
    """A physical change's value as text: ``[0.5, 0.5]`` -> ``"0.5"``, ``[0.5, 1.0]`` ->
    ``"0.5-1"``, ``2.0`` -> ``"2"`` (``number`` writes each number)."""
    if isinstance(v, (list, tuple)):
        return number(v[0]) if len(set(v)) == 1 else "-".join(map(number, v))
    return number(v)


def _dynamics_text(dynamics: Mapping[str, Any]) -> str:
    """``{"payload_kg": [10, 10]}`` -> ``"payload_kg 10"`` (row labels of a dynamics grid)."""
    return ", ".join(f"{k} {range_text(v)}" for k, v in dynamics.items())


def _params_text(params: Mapping[str, Any]) -> str:
    """``{"riser": [0.02, 0.05]}`` -> ``"riser 0.02-0.05"`` (row labels of a terrain grid)."""
    return ", ".join(
        f"{k} {'-'.join(f'{x:g}' for x in v)}" if isinstance(v, (list, tuple)) else f"{k} {v:g}"
        for k, v in params.items()
    )


def _faults_text(faults: Mapping[str, Any]) -> str:
    """``{"dropout": {"p": 0.2}}`` -> ``"dropout p 0.2"`` (row labels of a fault grid)."""
    return (
        "; ".join(f"{fault} " + ", ".join(f"{k} {v:g}" for k, v in params.items()) for fault, params in faults.items())
        or "no fault"
    )


def _value_tag(key: str, value: Any) -> str:
    if key == "ablate":
        return f"ablate{ablate_tag(value if isinstance(value, (list, tuple)) else [value])}"
    if key == "terrain_params":  # {"riser": [0.02, 0.05]} -> "riser0p02-0p05"
        return "_".join(
            f"{k}{'-'.join(map(_number_tag, v)) if isinstance(v, (list, tuple)) else _number_tag(v)}"
            for k, v in value.items()
        )
    if key == "sensor_faults":  # {"dropout": {"p": 0.2}} -> "dropout_p0p2"
        return (
            "_".join(
                f"{fault}_" + "_".join(f"{k}{_number_tag(v)}" for k, v in params.items())
                for fault, params in value.items()
            )
            or "nofault"
        )
    if key == "dynamics":  # {"friction_scale": [0.5, 0.5]} -> "friction_scale0p5"
        return "_".join(f"{k}{_range_tag(v)}" for k, v in value.items()) or "nominal"
    if isinstance(value, float):  # noise_std 0.03 -> "noise003" (Table IV's row names)
        return f"{'noise' if key == 'noise_std' else key}{value:g}".replace(".", "").replace("-", "m")
    return f"{key}{value}"


def load_study(name: str) -> Study:
    """The study ``conf/study/<name>.yaml``, grids expanded, every scenario validated."""
    return study_from_mapping(name, _load_yaml("study", name))


def study_from_mapping(name: str, data: Mapping[str, Any]) -> Study:
    """Validate a study mapping and expand it (its scenarios are read from ``conf/scenario``)."""
    return study_from_config(name, _checked(StudyConfig, data, f"study.{name}"))


def _variant_label(base: Scenario, variant: Mapping[str, Any]) -> str:
    """A grid row's label: the base's, with the terrain, noise, sensor fault or physical change
    the variant ran with."""
    label = base.label
    if "terrain_params" in variant:
        label = f"{label}, {_params_text(variant['terrain_params'])}"
    if "noise_std" in variant:
        label = f"{label}, sigma_n = {variant['noise_std']:g} m"
    if "sensor_faults" in variant:
        label = f"{label}, {_faults_text(variant['sensor_faults'])}"
    if "dynamics" in variant:
        label = f"{label}, {_dynamics_text(variant['dynamics'])}"
    return label


def _expand_grid(cfg: StudyConfig, bases: list[Scenario]) -> list[Scenario]:
    """Each base scenario under each combination of the grid's values (and the bases first,
    with ``include_base``)."""
    keys = list(cfg.grid)
    scenarios = list(bases) if cfg.include_base else []
    for base in bases:
        for values in itertools.product(*(cfg.grid[k] for k in keys)):
            variant = dict(zip(keys, values))
            tag = "_".join(_value_tag(k, v) for k, v in variant.items())
            s = base.with_overrides(**variant)
            s = replace(s, label=_variant_label(base, variant))
            scenarios.append(replace(s, name=f"{base.name}_{tag}", base=base.name, variant=variant))
    return scenarios


def study_from_config(name: str, cfg: StudyConfig) -> Study:
    """The study ``name`` of a checked ``StudyConfig``, expanded (its scenarios are read from
    ``conf/scenario``; a layout of LAYOUTS, grid keys that are scenario keys, a reference for
    and only for table4: the schema's rules)."""
    where = f"study {name!r}"
    bases = [load_scenario(n) for n in cfg.scenarios]
    scenarios = _expand_grid(cfg, bases) if cfg.grid else bases
    rows = tuple(s.name for s in scenarios)
    if cfg.reference is not None and cfg.reference not in rows:
        scenarios.append(load_scenario(cfg.reference))
    figures = tuple(cfg.figures or ())
    names = {s.name for s in scenarios}
    for i, fig in enumerate(figures):  # kind: one of FIGURE_KINDS, its field's rule (a list's items are not walked)
        _checked(FigureConfig, fig, f"study.{name}.figures[{i}]", check=checked)
        missing = [n for n in fig.scenarios if n not in names]
        if missing or not fig.name or not fig.scenarios:
            raise EvaluationError(
                f"{where}: figure {fig!r} needs a name and scenarios of the study (not in it: {missing})"
            )
    if len(names) != len(scenarios):
        raise EvaluationError(f"{where}: a scenario appears twice")
    return Study(
        name=name,
        title=str(cfg.title or name),
        layout=cfg.layout,
        scenarios=tuple(scenarios),
        rows=rows,
        reference=cfg.reference,
        figures=figures,
    )


def single_study(scenario: Scenario, layout: str = "table3") -> Study:
    """A one-scenario study (what ``scenario=NAME`` runs)."""
    return Study(name=scenario.name, title=scenario.label, layout=layout, scenarios=(scenario,), rows=(scenario.name,))


# ------------------------------------------------------------ applying to the configs


def env_config(scenario: Scenario, base_env_cfg: Mapping, num_envs: int) -> dict:
    """The env config of ``scenario``: ``base_env_cfg`` with the scenario's overrides."""
    cfg = copy.deepcopy(dict(base_env_cfg))
    cfg["num_envs"] = int(num_envs)
    cfg["episode_length_s"] = float(scenario.episode_length_s)
    cfg["goal"] = scenario.goal
    task = dict(cfg.get("task", {}))
    task.update(
        terrain=scenario.terrain,
        vx=[scenario.vx, scenario.vx],
        vy=[scenario.vy, scenario.vy],
        zero_below=0.0,
        yaw_ref=0.0,
        yaw_lead=scenario.yaw_lead,
    )
    cfg["task"] = task
    terrain = dict(cfg.get("terrain", {}))
    terrain[scenario.terrain] = {
        **dict(terrain.get(scenario.terrain) or {}),
        **copy.deepcopy(dict(scenario.terrain_params)),
    }
    cfg["terrain"] = terrain
    # A scenario is one fixed terrain distribution: a policy trained with terrain levels is
    # evaluated on the scenario's obstacle sizes, not on the levels it reached.
    cfg["terrain_levels"] = None
    # Its physics: the scenario's changes, else the paper's (not a trained policy's ranges).
    cfg["randomize"] = {**copy.deepcopy(NO_RANDOMIZATION), **copy.deepcopy(dict(scenario.dynamics))}
    return cfg


def _merge(base: dict, update: Mapping) -> dict:
    for k, v in update.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), Mapping):
            base[k] = _merge(dict(base[k]), v)
        else:
            base[k] = copy.deepcopy(v)
    return base


def transforms_config(
    scenario: Scenario, base_transforms_cfg: Mapping | None, overrides: Mapping | None = None
) -> dict:
    """The sensor-pipeline config of ``scenario``.

    ``base_transforms_cfg`` (the checkpoint's; ``None``: the paper's defaults) with the
    scenario's noise and a deterministic ablation of ``scenario.ablate``, then ``overrides``
    (the values the command line set with ``transforms.*``) on top.
    """
    from sparsevis.transforms import DEFAULT_SENSOR_CONFIG

    cfg = _merge(copy.deepcopy(DEFAULT_SENSOR_CONFIG), base_transforms_cfg or {})
    cfg["noise"] = {**cfg["noise"], "std": float(scenario.noise_std)}
    cfg["ablation"] = {**cfg["ablation"], "rays": list(scenario.ablate), "mask": None, "p": 0.0}
    for fault, params in scenario.sensor_faults.items():  # sections of SENSOR_FAULTS: the schema's rule
        cfg[fault] = {**cfg.get(fault, {}), **params}
    if overrides:
        cfg = _merge(cfg, overrides)
    return cfg
