"""MP4 episodes, streamed frame by frame and renamed into place only when complete."""

from __future__ import annotations

import os
from pathlib import Path

from equivdp3.spec import CONTROL_HZ

VIDEO_STRIDE = 2  # every 2nd control step: 50 Hz control -> 25 fps video


class VideoWriter:
    """``with VideoWriter(path) as video: video.append(frame)`` encodes into a hidden
    ``.<stem>.tmp.mp4`` beside ``path`` and moves it onto ``path`` (fsynced) on a clean exit;
    an exception leaves no partial file."""

    def __init__(self, path: str | Path, stride: int = VIDEO_STRIDE) -> None:
        if stride < 1:
            raise ValueError(f"stride must be >= 1, got {stride}")
        self.path = Path(path)
        self.stride = stride
        self.tmp = self.path.with_name(f".{self.path.stem}.tmp.mp4")
        self._writer = None
        self.frames = 0

    def __enter__(self) -> VideoWriter:
        import imageio.v2 as imageio

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = imageio.get_writer(
            self.tmp, fps=CONTROL_HZ / self.stride, codec="libx264", macro_block_size=1
        )
        return self

    def append(self, frame) -> None:
        self._writer.append_data(frame)
        self.frames += 1

    def __exit__(self, exc_type, *exc) -> None:
        self._writer.close()
        if exc_type is None:
            with open(self.tmp, "rb") as f:
                os.fsync(f.fileno())
            os.replace(self.tmp, self.path)
        elif self.tmp.exists():
            self.tmp.unlink()
