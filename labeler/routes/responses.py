"""How the API answers with JSON: never cached, since the labels change under the page."""

from __future__ import annotations

from typing import Any

from fastapi.responses import JSONResponse

NO_STORE = {"Cache-Control": "no-store"}


def uncached_json(content: Any, status_code: int = 200) -> JSONResponse:
    return JSONResponse(content, status_code, NO_STORE)
