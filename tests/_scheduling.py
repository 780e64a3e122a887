"""The suite's order across pytest-xdist workers: each test file on one worker (``--dist
loadfile``), the heaviest files first, so that a long file does not start last and run alone
(longest-processing-time-first). The weights are the files' measured seconds on one core
(2026-12-25, ``--durations``; docs/performance.md); a file not listed weighs its test count
in tenths of a second, xdist's own order."""

from __future__ import annotations

from xdist.scheduler import LoadFileScheduling

#: Seconds on one core of the files whose tests took longest, measured 2026-12-25.
FILE_SECONDS = {
    "tests/faults/test_fault_catalogue.py": 240.0,
    "tests/train/test_train_run.py": 65.0,
    "tests/train/test_train_cli.py": 53.0,
    "tests/evaluation/test_harness.py": 40.0,
    "tests/evaluation/test_cli.py": 29.0,
    "tests/train/test_train_levels.py": 25.0,
    "tests/transforms/test_ray_ablation.py": 24.0,
    "tests/schema/test_schema.py": 21.0,
    "tests/train/test_run_faults.py": 18.0,
    "tests/transforms/test_parallel_contract.py": 15.0,
    "tests/policies/test_demo_and_shipped_names.py": 12.0,
}


def file_weight(scope: str, n_tests: int) -> float:
    """A test file's expected seconds: measured, or a tenth of a second per test."""
    return FILE_SECONDS.get(scope, 0.1 * n_tests)


class HeaviestFileFirst(LoadFileScheduling):
    """``LoadFileScheduling`` whose queue of files is sorted by :func:`file_weight`, heaviest
    first, before the first file is handed out."""

    _sorted = False

    def _assign_work_unit(self, node) -> None:
        if not self._sorted:
            queue = sorted(self.workqueue.items(), key=lambda item: -file_weight(item[0], len(item[1])))
            self.workqueue.clear()
            self.workqueue.update(queue)
            self._sorted = True
        super()._assign_work_unit(node)
