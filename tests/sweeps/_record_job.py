"""A Hydra callback for the launcher tests: each job writes where it ran (pid, cores, torch
threads) to ``<sweep dir>/.jobs/<job number>.json``, after PinCores has pinned it (the job's
own output directory must stay empty for ``sparsevis.evaluate``)."""

import json
import os
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback


class RecordJob(Callback):
    def on_job_start(self, config, **kwargs):
        import torch

        hc = HydraConfig.get()
        out = Path(hc.sweep.dir) / ".jobs"
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{hc.job.num}.json").write_text(
            json.dumps(
                {"pid": os.getpid(), "cores": sorted(os.sched_getaffinity(0)), "threads": torch.get_num_threads()}
            )
        )
