#!/usr/bin/env bash
# The main job on the embedded default (CPU, MuJoCo), at toy scale, in about 15 minutes on
# 2 cores: set up .venv; record 5 scripted Task 2 demos and grow them to 20 with MimicGen;
# train the cpu preset for EquivDP3, PointNet and the blind control; evaluate each (and the
# scripted expert) on 20 ID and 20 camera-perturbed episodes; write the report.
# Idempotent and resumable: finished stages are skipped, interrupted ones resume.
# Usage: scripts/quickstart.sh [OUT]   (default: ./quickstart)
set -euo pipefail
started=$(date +%s)
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(mkdir -p "${1:-$root/quickstart}" && cd "${1:-$root/quickstart}" && pwd)"
bash "$root/scripts/setup.sh" sim
eq="$root/.venv/bin/equivdp3"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"  # one torch thread per process: the eval runs 2 workers

echo "[quickstart] invariance check (the paper's Table I)"
"$eq" check-invariance --trials 20 --out "$out/invariance.json"
echo "[quickstart] pipeline: generate -> train -> eval (grid 'quickstart', output in $out)"
"$eq" sweep --grid quickstart --launcher local --jobs 2 --out "$out" --data-root "$out"
"$eq" report --runs "$out" --out "$out/report"
# the wall clock of this call, set-up included (a resumed call counts only its own time)
wall=$(($(date +%s) - started))
printf '{"wall_s": %d, "finished": "%s", "cpu": "%s", "cores": %d}\n' \
    "$wall" "$(date -u +%Y-%m-%dT%H:%M:%SZ)" \
    "$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | cut -d: -f2 | sed 's/^ *//')" "$(getconf _NPROCESSORS_ONLN)" \
    > "$out/quickstart_time.json"
echo "[quickstart] done in $wall s (quickstart_time.json)"
