"""Schema of the ``transforms`` group (``conf/transforms/paper.yaml``): the sensor pipeline.

``sensor_pipeline`` also takes partial mappings (``{"noise": {"std": 0.03}}``) merged over the
paper's sensor, so these fields carry defaults, identical to ``conf/transforms/paper.yaml``
(a test pins them equal).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, List, Optional

from .rules import ruled

DEFAULT_LOW = 0.1
DEFAULT_HIGH = 8.0


@dataclass
class ClipConfig:
    low: float = DEFAULT_LOW
    high: float = DEFAULT_HIGH


@dataclass
class NoiseConfig:
    std: Any = 0.0  # m: one number or one per ray (a float or a list: no Union in OmegaConf 2.3)
    reclip: bool = True
    enabled: bool = True


@dataclass
class AblationConfig:
    rays: List[int] = field(default_factory=list)
    mask: Any = None  # null, or one bool per ray (a list or a tensor: Any)
    fill: Optional[float] = None
    p: float = 0.0
    resample: str = "episode"


@dataclass
class DropoutConfig:
    p: float = 0.0  # per ray and step (RayDropout); 0: off
    fill: Optional[float] = None  # null: clip.high, the sensor's maximum range (no echo)


@dataclass
class SpikesConfig:
    p: float = 0.0  # per ray and step (RaySpikes); 0: off
    low: float = DEFAULT_LOW
    high: float = DEFAULT_HIGH


@dataclass
class CalibrationConfig:
    std: float = 0.0  # per episode and ray: an offset in m (bias) or a gain 1 + N(0, std) (scale); 0: off


@dataclass
class StuckConfig:
    p: float = 0.0  # per episode and ray (RayStuck); 0: off


@dataclass
class LatencyConfig:
    steps: int = 0  # control steps (RayLatency); 0: off


@dataclass
class HistoryConfig:
    frames: int = ruled(0, ge=0, integer=True)  # earlier readings written to ray_history (RayHistory); 0: none
    stride: int = ruled(10, ge=1, integer=True)  # control steps between them


@dataclass
class TransformsConfig:
    ray_key: Any = "rays"  # a key or a nested key written as a list
    clip: ClipConfig = field(default_factory=ClipConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    ablation: AblationConfig = field(default_factory=AblationConfig)
    scale: CalibrationConfig = field(default_factory=CalibrationConfig)
    bias: CalibrationConfig = field(default_factory=CalibrationConfig)
    stuck: StuckConfig = field(default_factory=StuckConfig)
    spikes: SpikesConfig = field(default_factory=SpikesConfig)
    dropout: DropoutConfig = field(default_factory=DropoutConfig)
    latency: LatencyConfig = field(default_factory=LatencyConfig)
    history: HistoryConfig = field(default_factory=HistoryConfig)
