"""Choose MuJoCo's offscreen OpenGL backend before anything imports mujoco.

Unset, MuJoCo tries GLFW, which needs a display: on a headless machine it prints DISPLAY
errors and can hang. EGL (Mesa llvmpipe) works without a GPU or display; OSMesa is the
fallback when no EGL library is present.
"""

from __future__ import annotations

import ctypes.util
import os

_BACKENDS_IN_ORDER: tuple[tuple[str, str], ...] = (("egl", "EGL"), ("osmesa", "OSMesa"))


def select_default_backend() -> str | None:
    """Set `MUJOCO_GL` (and `PYOPENGL_PLATFORM`) when the user has not; return the choice."""
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        return chosen
    for backend, library in _BACKENDS_IN_ORDER:
        if ctypes.util.find_library(library):
            os.environ["MUJOCO_GL"] = backend
            os.environ.setdefault("PYOPENGL_PLATFORM", backend)
            return backend
    return None
