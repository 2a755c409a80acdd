"""The resumable episode log ``episodes.jsonl``: one ``EpisodeRecord`` per line.

Each record is appended whole (one write + fsync, ``equivdp3.io.append_jsonl``), so after a
kill the file holds complete records only (a torn last line is dropped and repaired on the
next append). On resume every record must belong to this evaluation: the same policy_id,
task and condition, and the scene seed the seed schedule gives its episode index; anything
else is refused rather than mixed in, and so is a log written by another simulation version
(the task's ``stamp.sim_hash``, kept in ``log_spec.json``). Episodes already present are not run again, and a
duplicated episode index is refused, so a resumed log has no lost and no duplicated episodes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from equivdp3.eval.exceptions import EvalLocked, RecordMismatch
from equivdp3.eval.seeds import episode_seeds
from equivdp3.io import append_jsonl, atomic_write_json, exclusive_lock, read_jsonl
from equivdp3.records import EpisodeRecord
from equivdp3.stamp import sim_hash


@dataclass(frozen=True)
class LogIdentity:
    task: str
    condition: str
    policy_id: str
    seed: int  # the evaluation seed the episode seeds derive from
    runner: str = "sync"
    max_steps: int | None = None  # a smoke cap; kept in ``log_spec.json`` beside the log
    precision: str | None = None  # the planner's resolved inference path (None: expert)
    device: str | None = None
    allow_mixed_precision: bool = False
    probe: str | None = None


class EpisodeLog:
    def __init__(self, path: Path, identity: LogIdentity) -> None:
        self.path = Path(path)
        self.identity = identity

    def load(self) -> dict[int, EpisodeRecord]:
        """The episodes already logged, by index; raises RecordMismatch on a foreign record."""
        if not self.path.exists():
            return {}
        ident = self.identity
        spec = self.spec_path
        if spec.exists():
            written = json.loads(spec.read_text())
            # a log of this very code under the whole-simulation hash (written before logs
            # carried their task's) is of this simulation too
            if written.get("sim") not in (None, sim_hash(ident.task), sim_hash()):
                raise RecordMismatch(
                    f"{self.path} was written by another simulation version (sim "
                    f"{written['sim']}, this code's is {sim_hash(ident.task)}); episodes of two "
                    "simulations would be pooled. Pass another --out, or move the file away."
                )
            stored = written.get("max_steps")
            if stored != ident.max_steps:
                raise RecordMismatch(
                    f"{self.path} was written with max_steps={stored}, this evaluation has "
                    f"max_steps={ident.max_steps}; capped and uncapped episodes do not mix. "
                    "Use the same --max-steps or another --out."
                )
        out: dict[int, EpisodeRecord] = {}
        for line_no, raw in enumerate(read_jsonl(self.path), start=1):
            rec = EpisodeRecord.from_json(raw)
            where = f"{self.path} line {line_no} (episode {rec.episode})"
            for field_name in ("policy_id", "task", "condition", "runner", "probe"):
                got, want = getattr(rec, field_name), getattr(ident, field_name)
                if got != want:
                    raise RecordMismatch(
                        f"{where}: {field_name} is {got!r}, this evaluation's is {want!r}. "
                        "The file belongs to another evaluation: pass another --out, or move "
                        "the file away to start afresh."
                    )
            if not ident.allow_mixed_precision:
                for field_name in ("precision", "device"):
                    got, want = getattr(rec, field_name), getattr(ident, field_name)
                    if got is not None and want is not None and got != want:
                        raise RecordMismatch(
                            f"{where}: was planned with {field_name} {got!r}, this evaluation "
                            f"uses {want!r}; episodes of two inference paths would be pooled "
                            f"silently. Pass --precision/--device as before, another --out, or "
                            "--allow-mixed-precision to pool them anyway."
                        )
            want_seed = episode_seeds(ident.seed, rec.episode).scene
            if rec.seed != want_seed:
                raise RecordMismatch(
                    f"{where}: scene seed {rec.seed}, but --seed {ident.seed} gives {want_seed} "
                    "for this episode; the file was written with another --seed. Use that "
                    "seed or another --out."
                )
            if rec.episode in out:
                raise RecordMismatch(
                    f"{where}: episode {rec.episode} is logged twice; two evaluations wrote "
                    "into one file. Remove the duplicate lines or start afresh."
                )
            out[rec.episode] = rec
        return out

    @property
    def spec_path(self) -> Path:
        return self.path.with_name("log_spec.json")

    def append(self, record: EpisodeRecord) -> None:
        if not self.spec_path.exists():
            atomic_write_json(
                self.spec_path,
                {"max_steps": self.identity.max_steps, "sim": sim_hash(self.identity.task)},
            )
        append_jsonl(self.path, record.to_json())


def output_lock(out: Path):
    """Two evaluations never append to one log: an exclusive lock on ``<out>/.lock``."""
    out = Path(out)
    return exclusive_lock(
        out / ".lock",
        lambda: EvalLocked(
            f"{out} is being evaluated by another process right now; wait for it or pass "
            "another --out"
        ),
    )
