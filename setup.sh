#!/usr/bin/env bash
# One-step set-up: a virtual environment at .venv with sur-gym, its dev tools and the
# optional extras the tests cover (ray: --backend ray; video: MP4 through imageio-ffmpeg).
# torch is pinned to the CPU build through the constraint file (never a CUDA build).
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then "$PY" -m venv .venv; fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -c constraints/torch-cpu.txt -e '.[dev,ray,video]'
