"""The headless browser draws WebGL with the renderer `webgl_args` picks (real Chromium)."""

from __future__ import annotations

from pathlib import Path

import pytest

from collector.page_operator.chromium import MESA_WEBGL_ARGS, chromium_context, webgl_args

_RENDERER = """() => {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (!gl) return 'no WebGL 2';
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    return gl.getParameter(info.UNMASKED_RENDERER_WEBGL);
}"""


@pytest.mark.browser
def test_webgl_is_drawn_by_mesa_where_its_egl_is_installed(tmp_path: Path) -> None:
    with chromium_context(tmp_path / "profile", {"width": 320, "height": 240}) as context:
        page = context.new_page()
        page.set_content("<p>WebGL</p>")
        renderer = page.evaluate(_RENDERER)
    expected = "llvmpipe" if webgl_args() == MESA_WEBGL_ARGS else "SwiftShader"
    assert expected in renderer, renderer
