"""avil collector: the simulated feeding scene and the recording format."""

from collector import render_backend as _render_backend

_render_backend.select_default_backend()
