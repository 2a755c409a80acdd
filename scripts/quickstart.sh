#!/usr/bin/env bash
# The main job on the embedded default (CPU, MuJoCo): set up .venv, then run the pipeline.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh" sim
cd "$root"
"$root/.venv/bin/equivdp3" check-invariance
