"""Sweep status: done / running / failed / stale / pending counts over every planned job.

*done* comes from the artefacts (the same test that makes a re-run skip the job), the
other states from the markers the chains write (``sweep.markers``).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from equivdp3.sweep.jobs import Chain
from equivdp3.sweep.markers import STATES, marker_state, read_marker


@dataclass
class SweepStatus:
    states: dict[str, str]  # job key -> state
    errors: dict[str, str] = field(default_factory=dict)  # failed job key -> error

    def counts(self, kind: str | None = None) -> dict[str, int]:
        c = Counter(s for k, s in self.states.items() if kind is None or k.startswith(kind + "/"))
        return {s: c.get(s, 0) for s in STATES}

    def format(self) -> str:
        lines = [f"{'':8}" + "".join(f"{s:>9}" for s in STATES) + f"{'total':>9}"]
        kinds = ["train", "eval", None]
        if any(k.startswith("generate/") for k in self.states):
            kinds.insert(0, "generate")
        for kind in kinds:
            c = self.counts(kind)
            lines.append(
                f"{kind or 'all':8}"
                + "".join(f"{c[s]:>9}" for s in STATES)
                + f"{sum(c.values()):>9}"
            )
        for key, err in sorted(self.errors.items()):
            lines.append(f"failed: {key}: {err}")
        for key, s in sorted(self.states.items()):
            if s == "stale":
                lines.append(f"stale (interrupted, resumes on the next sweep): {key}")
        return "\n".join(lines)

    @property
    def finished(self) -> bool:
        return all(s == "done" for s in self.states.values())


def sweep_status(chains: list[Chain], state_dir: Path) -> SweepStatus:
    states: dict[str, str] = {}
    errors: dict[str, str] = {}
    for chain in chains:
        for job in chain.jobs:
            try:
                done = job.is_done()
            except Exception as e:  # a job that cannot even be inspected is a failed one
                states[job.key], errors[job.key] = "failed", repr(e)
                continue
            if done:
                states[job.key] = "done"
                continue
            marker = read_marker(state_dir, job.key)
            states[job.key] = marker_state(marker)
            if states[job.key] == "failed":
                errors[job.key] = str(marker.get("error"))
    return SweepStatus(states, errors)
