"""The page and its files, served from the `web` package by exact name only."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException
from fastapi.responses import Response

from web import WEB_FOLDER

_MEDIA_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
}


def page_routes() -> APIRouter:
    """`/` is the page; `/static/<name>` one of the `web` folder's page files, nothing else."""
    files = {
        path.name: path
        for path in WEB_FOLDER.iterdir()
        if path.is_file() and path.suffix in _MEDIA_TYPES
    }
    router = APIRouter()

    def serve(name: str) -> Response:
        path = files.get(name)
        if path is None:
            raise HTTPException(404, "no such page file")
        return Response(
            path.read_bytes(),
            media_type=_MEDIA_TYPES[path.suffix],
            headers={"Cache-Control": "no-cache"},
        )

    @router.get("/")
    def index() -> Response:
        return serve("index.html")

    @router.get("/static/{name}")
    def static(name: str) -> Response:
        return serve(name)

    return router
