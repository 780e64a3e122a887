"""The Warp backend's tests run on Warp's CPU device; they skip where the optional extra
(``pip install -e '.[warp]'``) is missing, and fail instead in CI with
``SPARSEVIS_REQUIRE_EXTRAS=1`` (``tests/_extras.py``). The first run compiles MJWarp's
kernels for the CPU (minutes; cached on disk by Warp), so they are marked slow."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
