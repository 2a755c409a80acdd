"""The headless OpenGL backend for rendering (videos, depth images).

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` when it is first imported, so
:func:`choose_gl_backend` must run before anything imports mujoco. It probes each candidate
(EGL, which works with Mesa's llvmpipe and no GPU, then OSMesa) in a short subprocess that
creates an offscreen context, because a failed backend cannot be swapped out of a running
process.
"""

from __future__ import annotations

import os
import subprocess
import sys

from equivdp3.sim.exceptions import RenderBackendError

HEADLESS_BACKENDS = ("egl", "osmesa")
_PROBE = (
    "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); "
    "r = mujoco.Renderer(m, 8, 8); r.render(); r.close()"
)


def _probe(backend: str, timeout_s: float = 60.0) -> str | None:
    """None if ``backend`` renders in a fresh interpreter, else the reason it does not."""
    env = {**os.environ, "MUJOCO_GL": backend}
    env.pop("PYOPENGL_PLATFORM", None)  # mujoco sets it to match MUJOCO_GL
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
    except subprocess.TimeoutExpired:
        return f"timed out after {timeout_s} s"
    if proc.returncode == 0:
        return None
    lines = (proc.stderr or proc.stdout).strip().splitlines()
    return lines[-1] if lines else f"exit code {proc.returncode}"


def choose_gl_backend() -> str:
    """Set ``MUJOCO_GL`` to a headless backend that works here and return its name.

    An explicit ``MUJOCO_GL`` is honoured (and checked); otherwise EGL, then OSMesa. If mujoco
    is already imported its backend is fixed: it is returned as is.
    """
    if "mujoco" in sys.modules:
        return os.environ.get("MUJOCO_GL", "")
    requested = os.environ.get("MUJOCO_GL")
    candidates = (requested,) if requested else HEADLESS_BACKENDS
    failures = []
    for backend in candidates:
        reason = _probe(backend)
        if reason is None:
            os.environ["MUJOCO_GL"] = backend
            return backend
        failures.append(f"{backend}: {reason}")
    raise RenderBackendError(
        "no OpenGL backend could render offscreen ("
        + "; ".join(failures)
        + "). Install Mesa's EGL (libegl1, libgl1-mesa-dri) or OSMesa (libosmesa6), or set "
        "MUJOCO_GL to a backend that works here"
    )
