#!/usr/bin/env bash
# Set up .venv (with the simulation, cluster and dev extras) and run the whole test suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh" sim,cluster,dev
cd "$root"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
exec "$root/.venv/bin/python" -m pytest "$@"
