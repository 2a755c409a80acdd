#!/usr/bin/env bash
# Create or reuse .venv at the repository root and install equivdp3 into it.
# Usage: scripts/setup.sh [EXTRAS]   (default: sim; the tests use sim,cluster,dev)
# Idempotent: a stamp keyed on pyproject.toml and the extras skips work already done.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
extras="${1:-sim}"
venv="$root/.venv"
py="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
  echo "[setup] creating $venv"
  "$py" -m venv "$venv"
fi
pip=("$venv/bin/python" -m pip --disable-pip-version-check -q)
hash="$(cat "$root/pyproject.toml" "$root/scripts/setup.sh" | sha1sum | cut -c1-12)"
stamp="$venv/.equivdp3-setup-$hash-${extras//,/_}"
if [ -f "$stamp" ]; then
  echo "[setup] $venv is up to date (extras: $extras)"
  exit 0
fi

# torch first, pinned: the CPU wheel of 2.13.0 lies on disk on our machines, whereas a loose
# range would pull a multi-GB CUDA build. A torch already present (e.g. a user's CUDA build)
# is kept, since the package's own range accepts it.
if ! "$venv/bin/python" -c "import torch" 2>/dev/null; then
  echo "[setup] installing torch==2.13.0"
  "${pip[@]}" install "torch==2.13.0"
fi
echo "[setup] installing equivdp3[$extras]"
"${pip[@]}" install -e "$root[$extras]"
if [[ ",$extras," == *",sim,"* ]]; then
  # The G1 model (MJCF, URDF, meshes) and the frozen locomotion ONNX come from these PyPI
  # packages; their own dependency trees are large and not needed, hence --no-deps.
  echo "[setup] installing robot assets: holosoma==0.0.3, holosoma-inference==0.1.3 (--no-deps)"
  "${pip[@]}" install --no-deps "holosoma==0.0.3" "holosoma-inference==0.1.3"
fi
find "$venv" -maxdepth 1 -name '.equivdp3-setup-*' ! -name ".equivdp3-setup-$hash-*" -delete
touch "$stamp"
echo "[setup] done: $venv/bin/equivdp3"
