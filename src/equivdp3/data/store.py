"""Zarr stores in DP3's layout: an append-only writer, a reader, and a validator.

Layout (zarr format 3 by default, format 2 read and optionally written)::

    data/point_cloud  (T, N, 3) float32   (DP3's own stores may hold (T, N, 6) with colour)
    data/state        (T, S)    float32
    data/action       (T, A)    float32
    data/<extra>      (T, ...)  float32   optional per-step arrays, e.g. data/object_pose
    meta/episode_ends (E,)      int64     cumulative: episode i is frames [ends[i-1], ends[i])
    root attributes   task, condition, generator, seeds, units, frames, equivdp3_version,
                      episode_meta (one dict per episode)

Integrity: the writer records a CRC-32 of each episode's frames per array in its
``episode_meta`` entry (``crc32``); reading a whole episode (``episode``, ``load``,
``validate``) checks it, so a flipped or deleted chunk (zarr reads a missing chunk as zeros)
is a ``DatasetCorrupt`` naming the episode, not silently different data. Stores without the
record (DP3's, or written before it) are read unchecked.

Durability: ``episode_ends`` is the commit record. An episode's frames are appended first,
its ``episode_meta`` entry next, and its end index last, so a crash at any point leaves a
store whose first ``len(episode_ends)`` episodes are complete. Readers trust
``episode_ends`` and ignore trailing frames; the writer cuts them (and any surplus
``episode_meta`` entry) when it reopens the store, so generation resumes where it stopped.
"""

from __future__ import annotations

import contextlib
import json
import os
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from equivdp3.data.exceptions import (
    DatasetCorrupt,
    DatasetError,
    DatasetLocked,
    NotEnoughEpisodes,
)
from equivdp3.io import exclusive_lock, space_errors_named

POINT_CLOUD = "data/point_cloud"
STATE = "data/state"
ACTION = "data/action"
EPISODE_ENDS = "meta/episode_ends"
CORE_ARRAYS = (POINT_CLOUD, STATE, ACTION)
REQUIRED_ATTRS = ("task", "condition", "generator", "seeds", "units", "frames")
# attributes that identify what a store holds: reopening with other values is refused
IDENTITY_ATTRS = ("task", "condition")
WRITER_ATTRS = ("episode_meta", "equivdp3_version")
CRC = "crc32"  # the episode_meta key holding {array: CRC-32 of the episode's float32 frames}
# what zarr and its codecs raise on bytes that do not decode (blosc, zstd, torn JSON)
DECODE_ERRORS = (RuntimeError, ValueError, TypeError, OSError, json.JSONDecodeError)
REMEDY = "the store is damaged on disk: regenerate it (delete it and run generate again) or restore a copy"


def _zarr():
    import zarr

    return zarr


def _open_group(path: str | os.PathLike, mode: str):
    zarr = _zarr()
    try:
        return zarr.open_group(str(path), mode=mode)
    except (FileNotFoundError, zarr.errors.GroupNotFoundError) as e:
        raise DatasetError(
            f"no zarr group at {path} ({type(e).__name__}); expected a DP3-layout store "
            "with data/point_cloud, data/state, data/action and meta/episode_ends"
        ) from None
    except DECODE_ERRORS as e:
        raise DatasetCorrupt(
            f"{path}: its group metadata (zarr.json; .zgroup/.zattrs in format 2) does not "
            f"decode ({e}); {REMEDY}"
        ) from None


def _crc(values: np.ndarray) -> int:
    return zlib.crc32(np.ascontiguousarray(values, dtype=np.float32).tobytes())


def _read(arr, name: str, start: int, stop: int) -> np.ndarray:
    try:
        return arr[start:stop]
    except DECODE_ERRORS as e:
        raise DatasetCorrupt(
            f"frames {start}-{stop} do not decode ({type(e).__name__}: {e}); {REMEDY}", name
        ) from None


def _get_array(root, name: str):
    try:
        node = root[name]
    except KeyError:
        node = None
    except DECODE_ERRORS as e:
        raise DatasetCorrupt(
            f"its array metadata (zarr.json; .zarray in format 2) does not decode ({e}); {REMEDY}",
            name,
        ) from None
    if node is None or not hasattr(node, "shape"):
        present = sorted(_list_arrays(root))
        raise DatasetError(
            f"missing array; the store holds {present or 'no arrays'}; a DP3-layout store "
            f"needs {', '.join((*CORE_ARRAYS, EPISODE_ENDS))}",
            array=name,
        )
    return node


def _list_arrays(root, prefix: str = "") -> list[str]:
    out = []
    for key in root.array_keys():
        out.append(prefix + key)
    for key in root.group_keys():
        out += _list_arrays(root[key], prefix + key + "/")
    return out


def _read_episode_ends(root, *, repair: bool = False) -> np.ndarray:
    arr = _get_array(root, EPISODE_ENDS)
    if arr.ndim != 1:
        raise DatasetError(f"expected a 1-D array, got shape {arr.shape}", array=EPISODE_ENDS)
    if not np.issubdtype(arr.dtype, np.integer):
        raise DatasetError(f"expected integers, got dtype {arr.dtype}", array=EPISODE_ENDS)
    ends = np.asarray(_read(arr, EPISODE_ENDS, 0, arr.shape[0]), dtype=np.int64)
    if repair:
        # a crash between resizing episode_ends and writing its chunk leaves fill values
        # (0) at the tail; such entries were never committed
        while len(ends) and (ends[-1] <= (ends[-2] if len(ends) > 1 else 0)):
            ends = ends[:-1]
    if len(ends) and ends[0] <= 0:
        raise DatasetError(
            f"the first episode ends at frame {ends[0]}; episodes must hold at least one "
            "frame (episode_ends is cumulative and strictly increasing)",
            array=EPISODE_ENDS,
        )
    steps = np.diff(ends)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise DatasetError(
            f"not strictly increasing at episode {i} ({ends[i - 1]} -> {ends[i]}); "
            "episode_ends must be cumulative end indices of non-empty episodes",
            array=EPISODE_ENDS,
        )
    return ends


@dataclass
class ReplayDataset:
    """A DP3-layout store opened for reading; array access is lazy (zarr).

    Only the first ``n_frames = episode_ends[-1]`` frames count; frames beyond (from an
    interrupted append) are ignored. Point clouds are returned as xyz (colour dropped).
    """

    path: Path
    root: Any
    episode_ends: np.ndarray
    attrs: dict
    num_points: int
    state_dim: int
    action_dim: int
    extra_keys: tuple[str, ...]
    trailing_frames: int = 0
    zarr_format: int = 3
    _arrays: dict = field(default_factory=dict, repr=False)

    @classmethod
    def open(cls, path: str | os.PathLike) -> ReplayDataset:
        """Open and check the structure (arrays, shapes, episode_ends); values are not
        scanned here (use :func:`validate` for that)."""
        path = Path(path)
        if not path.exists():
            raise DatasetError(f"no dataset at {path}: the path does not exist")
        root = _open_group(path, "r")
        ends = _read_episode_ends(root)
        arrays = {name: _get_array(root, name) for name in CORE_ARRAYS}
        pc, st, ac = (arrays[n] for n in CORE_ARRAYS)
        if pc.ndim != 3 or pc.shape[-1] < 3:
            raise DatasetError(
                f"expected shape (T, N, 3) (or (T, N, 6) with colour), got {pc.shape}",
                array=POINT_CLOUD,
            )
        if pc.shape[1] == 0:
            raise DatasetError("the clouds have N = 0 points", array=POINT_CLOUD)
        for name, arr in ((STATE, st), (ACTION, ac)):
            if arr.ndim != 2 or arr.shape[1] == 0:
                raise DatasetError(f"expected shape (T, D) with D > 0, got {arr.shape}", name)
        extras = []
        for key in root["data"].array_keys():
            name = f"data/{key}"
            if name not in CORE_ARRAYS:
                arrays[name] = _get_array(root, name)
                extras.append(key)
        n_frames = int(ends[-1]) if len(ends) else 0
        for name, arr in arrays.items():
            if not np.issubdtype(arr.dtype, np.number):
                raise DatasetError(f"expected a numeric dtype, got {arr.dtype}", array=name)
            if arr.shape[0] < n_frames:
                raise DatasetError(
                    f"holds {arr.shape[0]} frames but meta/episode_ends says the episodes "
                    f"end at frame {n_frames}; the store is truncated",
                    array=name,
                )
        trailing = max(arr.shape[0] for arr in arrays.values()) - n_frames
        attrs = dict(root.attrs.asdict())
        return cls(
            path=path,
            root=root,
            episode_ends=ends,
            attrs=attrs,
            num_points=int(pc.shape[1]),
            state_dim=int(st.shape[1]),
            action_dim=int(ac.shape[1]),
            extra_keys=tuple(sorted(extras)),
            trailing_frames=int(trailing),
            zarr_format=int(root.metadata.zarr_format),
            _arrays=arrays,
        )

    @property
    def n_episodes(self) -> int:
        return len(self.episode_ends)

    @property
    def n_frames(self) -> int:
        return int(self.episode_ends[-1]) if len(self.episode_ends) else 0

    @property
    def task(self) -> str:
        return str(self.attrs.get("task", "unknown"))

    @property
    def episode_meta(self) -> list[dict]:
        """The writer's per-episode dicts, without its integrity record."""
        return [
            {k: v for k, v in m.items() if k != CRC} if isinstance(m, Mapping) else m
            for m in list(self.attrs.get("episode_meta", []))[: self.n_episodes]
        ]

    def _raw_meta(self, i: int) -> Mapping:
        """Episode ``i``'s entry as the writer stored it (CRC included), or {}; one entry,
        not ``episode_meta``'s stripped copy of all of them."""
        metas = self.attrs.get("episode_meta", [])
        meta = metas[i] if i < len(metas) else {}
        return meta if isinstance(meta, Mapping) else {}

    def episode_bounds(self, i: int) -> tuple[int, int]:
        if not 0 <= i < self.n_episodes:
            raise IndexError(f"episode {i} out of range: the store has {self.n_episodes}")
        start = int(self.episode_ends[i - 1]) if i > 0 else 0
        return start, int(self.episode_ends[i])

    def array(self, name: str, start: int, stop: int) -> np.ndarray:
        """Frames [start, stop) of ``name`` ("point_cloud", "state", "action" or an extra)
        as float32; point clouds as xyz."""
        key = name if name.startswith("data/") else f"data/{name}"
        if key not in self._arrays:
            raise DatasetError(f"no such array; available: {sorted(self._arrays)}", array=key)
        out = _read(self._arrays[key], key, start, stop)
        if key == POINT_CLOUD:
            out = out[..., :3]
        return np.ascontiguousarray(out, dtype=np.float32)

    def episode(self, i: int, keys: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """Episode ``i``'s frames, checked against the writer's CRC-32 where it recorded one."""
        start, stop = self.episode_bounds(i)
        keys = keys or ("point_cloud", "state", "action", *self.extra_keys)
        out = {k: self.array(k, start, stop) for k in keys}
        recorded = self._raw_meta(i).get(CRC, {})
        for k, values in out.items():
            key = k if k.startswith("data/") else f"data/{k}"
            if key in recorded and _crc(values) != recorded[key]:
                raise DatasetCorrupt(
                    f"episode {i} (frames {start}-{stop}) differs from what was written (CRC-32 "
                    f"mismatch); {REMEDY}, or train without episode {i}",
                    key,
                )
        return out

    def step_subtasks(self, i: int) -> np.ndarray:
        """Episode ``i``'s subtask name at every step (a str array): MimicGen's stores list
        each episode's subtask spans in its ``episode_meta`` (``subtasks``), recorded expert
        stores index the root attribute ``subtasks`` per step (``data/subtask``)."""
        start, stop = self.episode_bounds(i)
        spans = self._raw_meta(i).get("subtasks")
        if spans:  # a step belongs to the last span begun by then (the settle steps too)
            spans = sorted(spans, key=lambda span: int(span["start"]))
            begun = np.searchsorted(
                [int(sp["start"]) for sp in spans], np.arange(stop - start), "right"
            )
            return np.array([sp["name"] for sp in spans], dtype=object)[np.maximum(begun - 1, 0)]
        vocabulary = list(self.attrs.get("subtasks") or [])
        if "data/subtask" not in self._arrays or not vocabulary:
            raise DatasetError(
                f"episode {i} has no subtask labels: neither episode_meta subtask spans nor "
                "data/subtask with the root attribute 'subtasks'",
                array="data/subtask",
            )
        index = self.array("subtask", start, stop).astype(np.int64)
        labelled = np.array([*vocabulary, ""], dtype=object)  # -1: before the first segment
        return labelled[np.where(index < 0, len(vocabulary), index)]

    def load(
        self, episodes: Iterable[int], keys: Sequence[str] = ("point_cloud", "state", "action")
    ) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Load the given episodes into memory: (arrays concatenated in the given order,
        their cumulative episode_ends). Values are checked for NaN/inf."""
        episodes = list(episodes)
        parts: dict[str, list[np.ndarray]] = {k: [] for k in keys}
        lengths = []
        for i in episodes:
            ep = self.episode(i, keys)
            for k in keys:
                _check_finite(ep[k], f"data/{k}", offset=self.episode_bounds(i)[0])
                parts[k].append(ep[k])
            lengths.append(len(ep[keys[0]]))
        if not episodes:
            raise DatasetError("no episodes selected to load")
        data = {k: np.concatenate(v, axis=0) for k, v in parts.items()}
        return data, np.cumsum(lengths).astype(np.int64)


def _jsonable(obj: Any) -> Any:
    """Plain-JSON copy of attributes (numpy scalars and arrays become numbers and lists)."""
    import json

    def default(o):
        if isinstance(o, np.ndarray | np.generic):
            return o.tolist()
        if isinstance(o, Path):
            return str(o)
        raise TypeError(f"attribute value {o!r} ({type(o).__name__}) is not JSON-serialisable")

    return json.loads(json.dumps(obj, default=default))


def _check_finite(values: np.ndarray, name: str, offset: int = 0) -> None:
    finite = np.isfinite(values)
    if not finite.all():
        bad = np.argwhere(~finite.reshape(len(values), -1).all(axis=1)).ravel()
        raise DatasetError(
            f"{int((~finite).sum())} non-finite (NaN/inf) values in {len(bad)} frames, first at "
            f"frame {offset + int(bad[0])}; regenerate or drop the affected episodes",
            array=name,
        )


def validate(
    path: str | os.PathLike, *, check_values: bool = True, min_episodes: int | None = None
) -> ReplayDataset:
    """Open a store and check everything training relies on; raise DatasetError naming the
    array and the problem. With ``check_values`` every committed frame is scanned (chunk by
    chunk) for NaN/inf."""
    ds = ReplayDataset.open(path)
    if ds.n_episodes == 0:
        raise DatasetError("the store holds no episodes", array=EPISODE_ENDS)
    if min_episodes is not None and ds.n_episodes < min_episodes:
        raise NotEnoughEpisodes(
            f"holds {ds.n_episodes} episodes, {min_episodes} needed", array=EPISODE_ENDS
        )
    if check_values:  # one episode at a time: decodes, CRC-32 where recorded, finite
        for i in range(ds.n_episodes):
            start = ds.episode_bounds(i)[0]
            for k, values in ds.episode(i).items():
                _check_finite(values, f"data/{k}", offset=start)
    return ds


def _compressor(zarr_format: int, level: int):
    if zarr_format == 2:
        import numcodecs

        return numcodecs.Blosc(cname="zstd", clevel=level, shuffle=numcodecs.Blosc.SHUFFLE)
    from zarr.codecs import BloscCodec

    return BloscCodec(cname="zstd", clevel=level, shuffle="shuffle")


def _lock_store(path: Path) -> contextlib.ExitStack:
    """The writer's lock on ``<store>.lock``, held until the returned stack is closed."""
    lock_path = path.with_name(path.name + ".lock")
    held = contextlib.ExitStack()
    held.enter_context(
        exclusive_lock(
            lock_path,
            lambda: DatasetLocked(
                f"{path} is being written by another process (lock {lock_path}); wait for it "
                "to finish or stop it before resuming"
            ),
        )
    )
    return held


class DatasetWriter:
    """Create a DP3-layout store, or reopen one, and append episodes one at a time.

    ``attrs`` must hold ``task, condition, generator, seeds, units, frames`` when the store
    is created; on reopen, ``task`` and ``condition`` must match the stored ones and other
    given attributes are updated. ``extra_keys`` names optional per-step arrays stored under
    ``data/``; every episode must supply exactly those. Chunks hold ``chunk_frames`` frames
    (point clouds) and 4x as many for the small arrays; Blosc-zstd compression.

    A writer holds an exclusive ``flock`` on ``<store>.lock`` until ``close()`` (or until it
    is garbage collected, or its process dies: the kernel then drops the lock), so two
    processes never append to one store and interleave its episodes.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        attrs: Mapping[str, Any] | None = None,
        extra_keys: Sequence[str] = (),
        chunk_frames: int = 256,
        zarr_format: int = 3,
        compression_level: int = 3,
    ):
        if chunk_frames < 1:
            raise ValueError(f"chunk_frames must be >= 1, got {chunk_frames}")
        if zarr_format not in (2, 3):
            raise ValueError(f"zarr_format must be 2 or 3, got {zarr_format}")
        self.path = Path(path)
        self.extra_keys = tuple(extra_keys)
        for key in self.extra_keys:
            if f"data/{key}" in CORE_ARRAYS or "/" in key or not key:
                raise ValueError(f"invalid extra key {key!r}: a plain name other than the core")
        self.chunk_frames = chunk_frames
        self._compression_level = compression_level
        self._lock = _lock_store(self.path)
        attrs = dict(attrs or {})
        try:
            if self.path.exists():
                self._reopen(attrs)
            else:
                missing = [k for k in REQUIRED_ATTRS if k not in attrs]
                if missing:
                    raise DatasetError(
                        f"creating {self.path}: attributes {missing} are missing; a new store "
                        f"needs {list(REQUIRED_ATTRS)}"
                    )
                self.root = _zarr().open_group(str(self.path), mode="w-", zarr_format=zarr_format)
                self.zarr_format = zarr_format
                self.root.create_group("data")
                self.root.create_group("meta")
                self.root.create_array(
                    EPISODE_ENDS, shape=(0,), chunks=(4096,), dtype="int64", fill_value=0
                )
                self._write_attrs(attrs, episode_meta=[])
                self.episode_ends = np.zeros(0, dtype=np.int64)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        """Release the store's lock (appending after this is an error of the caller)."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __enter__(self) -> DatasetWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ----------------------------------------------------------------------------------
    def _write_attrs(self, attrs: Mapping[str, Any], episode_meta: list[dict]) -> None:
        from equivdp3 import __version__

        merged = {k: v for k, v in attrs.items() if k not in WRITER_ATTRS}
        merged["equivdp3_version"] = __version__
        merged["episode_meta"] = episode_meta
        self.root.attrs.update(_jsonable(merged))
        self._episode_meta = list(episode_meta)

    def _reopen(self, attrs: dict) -> None:
        self.root = _open_group(self.path, "r+")
        self.zarr_format = int(self.root.metadata.zarr_format)
        stored = dict(self.root.attrs.asdict())
        for key in IDENTITY_ATTRS:
            if key in attrs and key in stored and attrs[key] != stored[key]:
                raise DatasetError(
                    f"{self.path} holds {key}={stored[key]!r} but the writer was given "
                    f"{attrs[key]!r}; write to another path or pass the same {key}",
                    array=key,
                )
        ends = _read_episode_ends(self.root, repair=True)
        n_frames = int(ends[-1]) if len(ends) else 0
        data = self.root["data"]
        present = set(data.array_keys())
        stored_extras = present - {n.split("/")[1] for n in CORE_ARRAYS}
        if present and stored_extras != set(self.extra_keys):
            raise DatasetError(
                f"{self.path} holds extra arrays {sorted(stored_extras)} but the writer was "
                f"given extra_keys={sorted(self.extra_keys)}; pass the stored ones",
                array="data",
            )
        for key in present:
            arr = data[key]
            if arr.shape[0] < n_frames:
                raise DatasetError(
                    f"holds {arr.shape[0]} frames but meta/episode_ends ends at {n_frames}; "
                    "the store lost committed frames and cannot be appended to",
                    array=f"data/{key}",
                )
            if arr.shape[0] > n_frames:  # frames of an episode whose end was never committed
                arr.resize((n_frames, *arr.shape[1:]))
        ends_arr = self.root[EPISODE_ENDS]
        if ends_arr.shape[0] != len(ends):
            ends_arr.resize((len(ends),))
        meta = list(stored.get("episode_meta", []))
        if len(meta) < len(ends):
            raise DatasetError(
                f"holds {len(meta)} entries for {len(ends)} committed episodes",
                array="episode_meta",
            )
        stored.update(attrs)
        self._write_attrs(stored, episode_meta=meta[: len(ends)])
        self.episode_ends = ends

    def _create_data_arrays(self, arrays: Mapping[str, np.ndarray]) -> None:
        for name, values in arrays.items():
            frames = self.chunk_frames if values.ndim >= 3 else self.chunk_frames * 4
            self.root.create_array(
                name,
                shape=(0, *values.shape[1:]),
                chunks=(frames, *values.shape[1:]),
                dtype="float32",
                compressors=_compressor(self.zarr_format, self._compression_level),
                fill_value=0.0,
            )

    # ----------------------------------------------------------------------------------
    @property
    def n_episodes(self) -> int:
        return len(self.episode_ends)

    def add_episode(
        self,
        point_cloud: np.ndarray,
        state: np.ndarray,
        action: np.ndarray,
        meta: Mapping[str, Any],
        extras: Mapping[str, np.ndarray] | None = None,
    ) -> int:
        """Append one episode (T frames); returns its index. Values must be finite and
        shapes must match the store's: point_cloud (T, N, 3), state (T, S), action (T, A)."""
        extras = dict(extras or {})
        if set(extras) != set(self.extra_keys):
            raise DatasetError(
                f"episode extras {sorted(extras)} do not match the store's extra_keys "
                f"{sorted(self.extra_keys)}",
                array="data",
            )
        arrays = {
            POINT_CLOUD: np.asarray(point_cloud, dtype=np.float32),
            STATE: np.asarray(state, dtype=np.float32),
            ACTION: np.asarray(action, dtype=np.float32),
        }
        arrays.update({f"data/{k}": np.asarray(v, dtype=np.float32) for k, v in extras.items()})
        pc = arrays[POINT_CLOUD]
        if pc.ndim != 3 or pc.shape[-1] != 3:
            raise DatasetError(f"expected shape (T, N, 3), got {pc.shape}", array=POINT_CLOUD)
        t = pc.shape[0]
        if t == 0:
            raise DatasetError("an episode needs at least one frame, got T = 0", POINT_CLOUD)
        for name, values in arrays.items():
            if name in (STATE, ACTION) and values.ndim != 2:
                raise DatasetError(f"expected shape (T, D), got {values.shape}", array=name)
            if values.ndim == 0 or values.shape[0] != t:
                raise DatasetError(
                    f"has {values.shape[0] if values.ndim else 0} frames, the point cloud {t}",
                    array=name,
                )
            _check_finite(values, name)
        data = self.root["data"]
        if not list(data.array_keys()):
            self._create_data_arrays(arrays)
        for name, values in arrays.items():
            stored = self.root[name]
            if tuple(stored.shape[1:]) != tuple(values.shape[1:]):
                raise DatasetError(
                    f"episode frames have shape {values.shape[1:]}, the store's "
                    f"{tuple(stored.shape[1:])}",
                    array=name,
                )
        if not isinstance(meta, Mapping):
            raise DatasetError(f"meta must be a dict, got {type(meta).__name__}", "episode_meta")
        # 1. frames, 2. episode_meta, 3. episode_ends (the commit). zarr writes each file
        # through a temporary and a rename, so a full disk leaves the committed episodes
        # whole and at most trailing frames, which the next writer cuts.
        meta = _jsonable({**meta, CRC: {name: _crc(v) for name, v in arrays.items()}})
        end = (int(self.episode_ends[-1]) if self.n_episodes else 0) + t
        with space_errors_named(
            self.path, f"the committed episodes ({self.n_episodes}) are intact"
        ):
            for name, values in arrays.items():
                self.root[name].append(values, axis=0)
            self.root.attrs["episode_meta"] = [*self._episode_meta, meta]
            self._episode_meta.append(meta)
            self.root[EPISODE_ENDS].append(np.array([end], dtype=np.int64))
        self.episode_ends = np.append(self.episode_ends, np.int64(end))
        return self.n_episodes - 1
