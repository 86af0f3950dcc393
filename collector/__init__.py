"""avil collector: record feeding demonstrations.

`collector.recording` is the recording format (MCAP, no simulator needed to read it);
`collector.sim` the simulated scene; `collector.capture` turns a running station into
recordings; `collector.expert` and `collector.teleop` are the two ways to demonstrate.
Importing the package picks MuJoCo's offscreen OpenGL backend before mujoco loads.
"""

from collector import render_backend as _render_backend

_render_backend.select_default_backend()
