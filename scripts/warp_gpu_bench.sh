#!/usr/bin/env bash
# The Warp backend on a GPU machine (issue 17): install, check against the CPU env, measure.
#
#   scripts/warp_gpu_bench.sh [OUT_DIR]        # default runs/warp_gpu_<date>
#
# Needs a CUDA build of torch 2.13 (the CPU wheel cannot hold CUDA tensors, and the Warp
# backend hands its device arrays to torch zero-copy). Writes OUT_DIR/figures.{json,md}
# and OUT_DIR/log.txt; about 5 minutes on an H100 after the first kernel compilation.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-runs/warp_gpu_$(date -u +%Y%m%d_%H%M%S)}
mkdir -p "$OUT"
if [ ! -d .venv-gpu ]; then python3 -m venv .venv-gpu; fi
. .venv-gpu/bin/activate
python -m pip install -q --upgrade pip
if ! python -c "import torch, sys; sys.exit(0 if torch.cuda.is_available() else 1)" 2>/dev/null; then
  # a CUDA build of the project's torch; TORCH_INDEX overrides the wheel index
  python -m pip install -q "torch==2.13.0" --index-url "${TORCH_INDEX:-https://download.pytorch.org/whl/cu128}"
fi
python -m pip install -q -e ".[test,warp]"
python - <<'PY'
import torch, warp as wp
assert torch.cuda.is_available(), "torch has no CUDA: install a CUDA build of torch 2.13 (TORCH_INDEX)"
wp.init()
print("torch", torch.__version__, "cuda", torch.version.cuda, torch.cuda.get_device_name(0), "| warp", wp.__version__)
PY
export MUJOCO_GL=egl
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv | tee "$OUT/log.txt"
# the CPU-tested equivalence tests, on Warp's CPU device (as in CI)
python -m pytest -q tests/envs_warp 2>&1 | tail -3 | tee -a "$OUT/log.txt"
python -m sparsevis.bench.warp_gpu --device cuda:0 --num-envs 1024 4096 8192 --seconds 10 --out "$OUT" 2>&1 \
  | grep -v "^Module " | tee -a "$OUT/log.txt"
echo "figures: $OUT/figures.md"
