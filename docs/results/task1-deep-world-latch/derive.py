"""A trained run with ``policy.world_latch`` switched on: the same weights and split, the
saved planner config and the run's recorded one (which names the new folder) with
``world_latch: true``, so its ``policy_id`` differs and its evaluation logs land beside it,
never mixed with the original's. The latch acts only in closed loop, so nothing needs
training again.

    .venv/bin/python docs/results/task1-deep-world-latch/derive.py SOURCE_RUN DEST_RUN

SOURCE_RUN is a trained run directory (weights are not committed); DEST_RUN must not exist.
"""

import json
import shutil
import sys
from pathlib import Path

from equivdp3.io import atomic_write_json
from equivdp3.policy import DP3Planner


def main() -> None:
    source, dest = Path(sys.argv[1]), Path(sys.argv[2])
    if dest.exists():
        raise SystemExit(f"{dest} exists; choose a new directory")
    (dest / "policy").mkdir(parents=True)
    for name in ("split.json", "train_log.jsonl"):
        shutil.copy2(source / name, dest / name)
    shutil.copy2(source / "policy" / "model.safetensors", dest / "policy" / "model.safetensors")
    policy = json.loads((source / "policy" / "config.json").read_text())
    policy["planner"]["world_latch"] = True
    atomic_write_json(dest / "policy" / "config.json", policy)
    run = json.loads((source / "config.json").read_text())
    run["policy"]["world_latch"] = True
    run["train"]["out"] = str(dest)  # where the run now lies, as a sweep's run names itself
    atomic_write_json(dest / "config.json", run)
    DP3Planner.from_pretrained(dest / "policy")  # the config is valid for this code
    print(f"{dest}: {source} with world_latch on")


if __name__ == "__main__":
    main()
