#!/usr/bin/env bash
# The Warp backend on a GPU machine (issue 17): check against the CPU env, measure the env and
# a short training.
#
#   scripts/warp_gpu_bench.sh [--install] [OUT_DIR]      # default OUT_DIR runs/warp_gpu_<date>
#
# Needs a python whose torch is a CUDA build (the CPU wheel cannot hold CUDA tensors, and the
# Warp backend hands its device arrays to torch zero-copy) with this package and its [warp]
# extra installed: $PYTHON if set, else .venv-gpu/bin/python if present, else python3. Nothing
# is downloaded unless --install (or SPARSEVIS_INSTALL=1) is given: GPU machines often have no
# network. --install creates .venv-gpu and pip-installs a CUDA torch 2.13 (index TORCH_INDEX,
# default cu128) and ".[test,warp]" into it first.
# Writes OUT_DIR/figures.{json,md} and OUT_DIR/log.txt; about 5 minutes on an H100 after the
# first kernel compilation.
set -euo pipefail
cd "$(dirname "$0")/.."
INSTALL=${SPARSEVIS_INSTALL:-0}
if [ "${1:-}" = "--install" ]; then INSTALL=1; shift; fi
OUT=${1:-runs/warp_gpu_$(date -u +%Y%m%d_%H%M%S)}
if [ "$INSTALL" = 1 ]; then
  if [ ! -d .venv-gpu ]; then python3 -m venv .venv-gpu; fi
  .venv-gpu/bin/python -m pip install -q --upgrade pip
  if ! .venv-gpu/bin/python -c "import torch, sys; sys.exit(0 if torch.cuda.is_available() else 1)" 2>/dev/null; then
    .venv-gpu/bin/python -m pip install -q "torch==2.13.0" --index-url "${TORCH_INDEX:-https://download.pytorch.org/whl/cu128}"
  fi
  .venv-gpu/bin/python -m pip install -q -e ".[test,warp]"
fi
if [ -z "${PYTHON:-}" ]; then
  if [ -x .venv-gpu/bin/python ]; then PYTHON=.venv-gpu/bin/python; else PYTHON=python3; fi
fi
"$PYTHON" - <<'PY' || exit 2
import sys
try:
    import torch
except ImportError:
    sys.exit(f"{sys.executable}: no torch; set PYTHON to a python with a CUDA build of torch 2.13, or rerun with --install (needs network)")
if not torch.cuda.is_available():
    why = "a CPU build" if torch.version.cuda is None else f"built for CUDA {torch.version.cuda}, but sees no GPU"
    sys.exit(f"{sys.executable}: torch {torch.__version__} is {why}; set PYTHON to a python with a CUDA build "
             "of torch 2.13, or rerun with --install (needs network)")
try:
    import mujoco_warp, warp as wp, sparsevis  # noqa: F401
except ImportError as err:
    sys.exit(f"{sys.executable}: {err}; install this package with its extra: pip install -e '.[test,warp]' (or --install)")
wp.init()
print("torch", torch.__version__, "cuda", torch.version.cuda, torch.cuda.get_device_name(0), "| warp", wp.__version__)
PY
mkdir -p "$OUT"
export MUJOCO_GL=egl
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv | tee "$OUT/log.txt"
# the CPU-tested equivalence tests, on Warp's CPU device (as in CI)
"$PYTHON" -m pytest -q tests/envs_warp 2>&1 | tail -3 | tee -a "$OUT/log.txt"
"$PYTHON" -m sparsevis.bench.warp_gpu --device cuda:0 --num-envs 1024 4096 8192 --seconds 10 --out "$OUT" 2>&1 \
  | grep -v "^Module " | tee -a "$OUT/log.txt"
echo "figures: $OUT/figures.md"
