"""``equivdp3 generate``: MimicGen-style generation into a DP3-layout store, resumable.

Attempts run in index order ``0, 1, 2, ...`` (seeds from ``(seed, attempt)``); each success
is appended as one episode (clouds (T, 1024, 3), state (T, 28), action (T, 23)) in attempt
order, then the attempt log in the root attributes is updated. An interrupted run is resumed
with ``resume=True``: the store keeps every committed episode (``data.store``'s durable
append), and generation continues at the first attempt not yet logged, so the resumed store
equals an uninterrupted one. A failure logged and then lost is simply re-run (deterministic).

Root attributes beyond the store's required ones: ``sources`` (path, names, fingerprint),
``mimicgen`` (the settings a resume must match) and ``generation`` (attempts, successes,
success rate, failure counts and the per-attempt log ``[attempt, success, reason, steps]``).
"""

from __future__ import annotations

import json
import time
from collections import Counter
from dataclasses import dataclass, replace
from typing import Any

from equivdp3.data.exceptions import DatasetError
from equivdp3.data.schema import read_attrs, root_attrs
from equivdp3.mimicgen.annotation import subtasks_for
from equivdp3.mimicgen.config import EpisodeConfig, GenerateConfig
from equivdp3.mimicgen.exceptions import MimicGenError
from equivdp3.mimicgen.sources import fingerprint, load_sources
from equivdp3.mimicgen.workers import RunnerSpec, ordered_outcomes

GENERATOR = "equivdp3.mimicgen"


@dataclass
class GenerationReport:
    """What a run did (timings are reported, never stored: the store stays deterministic)."""

    out: str
    episodes: int
    attempts: int
    success_rate: float
    failures: dict[str, int]
    complete: bool
    new_attempts: int = 0
    new_episodes: int = 0
    seconds: float = 0.0
    workers: int = 1

    @property
    def episodes_per_minute(self) -> float:
        return 60.0 * self.new_episodes / self.seconds if self.seconds > 0 else 0.0

    def summary(self) -> str:
        state = "complete" if self.complete else "INCOMPLETE (attempt budget spent)"
        return (
            f"{self.out}: {self.episodes} episodes from {self.attempts} attempts "
            f"(generation success rate {100 * self.success_rate:.1f}%), {state}; this run: "
            f"{self.new_episodes} episodes / {self.new_attempts} attempts in {self.seconds:.0f} s "
            f"({self.episodes_per_minute:.1f} episodes/min, {self.workers} workers); "
            f"failures {dict(self.failures) or 'none'}"
        )


def _summary(log: list[list]) -> dict[str, Any]:
    successes = sum(1 for entry in log if entry[1])
    failures = Counter(entry[2] for entry in log if not entry[1])
    return {
        "attempts": len(log),
        "successes": successes,
        "success_rate": successes / len(log) if log else 0.0,
        "failures": dict(sorted(failures.items())),
        "attempt_log": log,
    }


def _base_attrs(config: GenerateConfig, sources, source_fp: str) -> dict[str, Any]:
    seeds = {
        "seed": config.seed,
        "attempt": "SeedSequence([seed, attempt]).spawn(2) -> (scene seed, selection+noise)",
    }
    return root_attrs(
        config.task,
        config.condition,
        GENERATOR,
        seeds,
        sources={
            "path": str(config.sources),
            "names": [s.name for s in sources],
            "fingerprint": source_fp,
        },
        mimicgen=config.identity(),
    )


def _stored_attrs(path) -> dict[str, Any]:
    try:
        return read_attrs(path)
    except DatasetError:
        raise MimicGenError(
            f"{path} exists but is not a zarr store; choose another --out"
        ) from None


def _check_resumable(attrs: dict[str, Any], config: GenerateConfig, source_fp: str) -> None:
    """Refuse to continue a store made by something else, or with other settings/sources."""
    if attrs.get("generator") != GENERATOR:
        raise MimicGenError(
            f"{config.out} was not written by {GENERATOR} (generator "
            f"{attrs.get('generator')!r}); write to another path"
        )
    stored = attrs.get("mimicgen")
    if stored != json.loads(json.dumps(config.identity())):  # as stored (tuples -> lists)
        raise MimicGenError(
            f"{config.out} was generated with other settings {stored}, not {config.identity()}; "
            "resume with the same task, condition, seed and episode settings"
        )
    stored_fp = attrs.get("sources", {}).get("fingerprint")
    if stored_fp != source_fp:
        raise MimicGenError(
            f"{config.out} was generated from other sources (fingerprint {stored_fp}, now "
            f"{source_fp}); resume with the same --sources"
        )


def _attempt_log(writer) -> list[list]:
    """The attempt log of a reopened store, reconciled with its committed episodes.

    A success is committed (episode_ends) before the log is updated, so at most the last
    committed episode can be missing from the log; a logged failure is never lost, and one
    lost with an interrupted attribute write is just run again (it is deterministic).
    """
    attrs = dict(writer.root.attrs.asdict())
    log = [list(e) for e in attrs.get("generation", {}).get("attempt_log", [])]
    metas = list(attrs.get("episode_meta", []))[: writer.n_episodes]
    kept = [int(m["attempt"]) for m in metas]
    if kept and kept[-1] == len(log):
        log.append([kept[-1], True, None, int(metas[-1].get("n_steps", 0))])
    logged = [int(e[0]) for e in log if e[1]]
    if logged != kept:
        raise MimicGenError(
            f"the attempt log's successes {logged[:8]} do not match the stored episodes' "
            f"attempts {kept[:8]}; the store is inconsistent: regenerate it"
        )
    return log


def generate(config: GenerateConfig) -> GenerationReport:
    """Generate ``config.n`` successful episodes (or resume a partial store)."""
    from tqdm import tqdm

    from equivdp3.data import DatasetWriter

    if config.out.exists() and not config.resume:
        raise MimicGenError(
            f"{config.out} already exists; pass --resume to continue it or choose another --out"
        )
    sources = load_sources(config.sources, config.task)
    source_fp = fingerprint(sources)
    existed = config.out.exists()
    if existed:
        _check_resumable(_stored_attrs(config.out), config, source_fp)
    writer = DatasetWriter(config.out, attrs=_base_attrs(config, sources, source_fp))
    log = _attempt_log(writer) if existed else []
    spec = RunnerSpec(
        task=config.task,
        condition=config.condition,
        env_options=dict(config.env_options),
        sources=sources,
        specs=subtasks_for(config.task),
        episode=config.episode,
        seed=config.seed,
    )
    start_attempts, start_episodes = len(log), writer.n_episodes
    t0 = time.perf_counter()
    bar = tqdm(
        total=config.n,
        initial=min(writer.n_episodes, config.n),
        unit="ep",
        desc=f"generate {config.task}",
        disable=not config.progress,
    )
    try:
        if writer.n_episodes < config.n and len(log) < config.attempt_budget:
            outcomes = ordered_outcomes(spec, first=len(log), workers=config.workers)
            try:
                for outcome in outcomes:
                    result = outcome.attempt
                    if result.success:
                        meta = {**result.meta(), "n_steps": result.n_steps}
                        writer.add_episode(outcome.clouds, outcome.states, result.labels, meta)
                        bar.update(1)
                    log.append(
                        [result.attempt, result.success, result.failure_reason, result.n_steps]
                    )
                    summary = _summary(log)
                    writer.root.attrs["generation"] = summary
                    bar.set_postfix(attempts=len(log), rate=f"{summary['success_rate']:.2f}")
                    if writer.n_episodes >= config.n or len(log) >= config.attempt_budget:
                        break
            finally:
                outcomes.close()
        writer.root.attrs["generation"] = _summary(log)
    finally:
        bar.close()
        writer.close()
    summary = _summary(log)
    return GenerationReport(
        out=str(config.out),
        episodes=writer.n_episodes,
        attempts=len(log),
        success_rate=summary["success_rate"],
        failures=summary["failures"],
        complete=writer.n_episodes >= config.n,
        new_attempts=len(log) - start_attempts,
        new_episodes=writer.n_episodes - start_episodes,
        seconds=time.perf_counter() - t0,
        workers=config.workers,
    )


def run(config: GenerateConfig, make_sources: int = 0, source_seed: int = 0) -> GenerationReport:
    """``equivdp3 generate``: record ``make_sources`` expert sources first when asked (a
    store already holding them is reused), then generate."""
    if make_sources:
        from equivdp3.mimicgen.sources import make_sources as record_sources

        record_sources(
            config.task, config.sources, make_sources, condition=config.condition, seed=source_seed
        )
    elif not config.sources.exists():
        raise MimicGenError(
            f"no source store at {config.sources}; record one with `equivdp3 record --task "
            f"{config.task} --out {config.sources}` or pass --make-sources K"
        )
    return generate(config)


def run_command(
    *,
    sources,
    out,
    task: str | None = None,
    n: int | None = None,
    recipe: str | None = None,
    make_sources: int | None = None,
    source_seed: int | None = None,
    correction: float | None = None,
    **options: Any,
) -> GenerationReport:
    """The ``generate`` command: a recipe (recipes.py) supplies task, episode count and the
    number of sources to record; explicit task / n / make_sources override it. ``options``
    are the other GenerateConfig fields (condition, seed, workers, resume, ...);
    ``correction`` sets the episode's (EpisodeConfig.correction)."""
    from equivdp3.mimicgen.recipes import get_recipe

    if recipe is not None:
        r = get_recipe(recipe)
        if task is not None and task != r.task:
            raise MimicGenError(f"recipe {recipe} is for task {r.task}, --task says {task}")
        task, n = r.task, n if n is not None else r.n_episodes
        make_sources = r.n_sources if make_sources is None else make_sources
        source_seed = r.source_seed if source_seed is None else source_seed
        options.setdefault("seed", r.seed)
        options.setdefault("episode", r.episode)
    if task is None or n is None:
        raise MimicGenError("pass --task and --n, or --recipe (one per task)")
    if correction is not None:
        episode = options.get("episode", EpisodeConfig())
        options["episode"] = replace(episode, correction=correction)
    config = GenerateConfig(task=task, sources=sources, out=out, n=n, **options)
    return run(config, make_sources=make_sources or 0, source_seed=source_seed or 0)
