"""The fault catalogue reuses the training tests' tiny configs (tests/train/_train_util.py) and
fixtures (tests/train/conftest.py: capture_updates, copy_run, no_env)."""

import importlib.util
import os
import sys

_TRAIN = os.path.join(os.path.dirname(__file__), os.pardir, "train")
sys.path.insert(0, _TRAIN)
_spec = importlib.util.spec_from_file_location("train_fixtures", os.path.join(_TRAIN, "conftest.py"))
_train_fixtures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_train_fixtures)
capture_updates = _train_fixtures.capture_updates
copy_run = _train_fixtures.copy_run
no_env = _train_fixtures.no_env
