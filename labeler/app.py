"""The labeler's web app: `create_app(config)` returns the FastAPI application.

Every API route lives under `/api` (the routers of `labeler.routes`); the page is `/` and
its files `/static/<name>`. Frames are read straight from the MCAP files by index; labels
live in a `LabelStore`, the SQLite file of the config unless the caller gives another.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from labeler.config import LabelerConfig
from labeler.frame_source import FrameSource
from labeler.label_store import LabelStore, VersionConflict
from labeler.routes import exchange, frames, labels, recordings
from labeler.routes.responses import uncached_json
from labeler.routes.state import LabelerState
from labeler.security import SecurityMiddleware, token_cookie_name
from labeler.sqlite_store import SqliteLabelStore
from labeler.web_files import page_routes


def create_app(config: LabelerConfig, store: LabelStore | None = None) -> FastAPI:
    """The app over `config.recordings_folder`. Without `store` it opens the SQLite store at
    `config.database` and closes it at shutdown; a given store stays its caller's to close.
    The recordings it opens close at shutdown."""
    opened: SqliteLabelStore | None = None
    if store is None:
        store = opened = SqliteLabelStore(config.database)
    state = LabelerState(config, config.recordings_folder.resolve(), store, FrameSource())

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        yield
        state.frame_source.close()
        if opened is not None:
            opened.close()

    app = FastAPI(
        title="avil labeler", lifespan=lifespan, docs_url=None, redoc_url=None, openapi_url=None
    )
    app.state.labeler = state
    app.add_middleware(
        SecurityMiddleware,
        allowed_hosts=config.allowed_hosts,
        token=config.token,
        token_cookie=token_cookie_name(config.port),
        max_body_bytes=config.max_body_bytes,
    )
    app.include_router(page_routes())
    for concern in (recordings, frames, labels, exchange):
        app.include_router(concern.router)
    app.add_exception_handler(VersionConflict, _version_conflict)
    app.add_exception_handler(RequestValidationError, _invalid_request)
    return app


async def _version_conflict(_request: Request, error: VersionConflict) -> JSONResponse:
    """409 with the frame's current annotation, so the page can show what changed."""
    return uncached_json({"detail": str(error), "current": error.current.to_dict()}, 409)


_MAX_LISTED_ERRORS = 5


async def _invalid_request(_request: Request, error: RequestValidationError) -> JSONResponse:
    """422 with one line naming each bad field and what it should be. The bad values are not
    echoed: they may be what JSON cannot carry back (NaN, lone surrogates)."""
    errors = error.errors()
    lines = [f"{_field(e['loc'])}: {e['msg']}" for e in errors[:_MAX_LISTED_ERRORS]]
    if len(errors) > _MAX_LISTED_ERRORS:
        lines.append(f"and {len(errors) - _MAX_LISTED_ERRORS} more")
    return uncached_json({"detail": "; ".join(lines)}, 422)


def _field(location: tuple[int | str, ...]) -> str:
    """`body.boxes.0.x_min`; a key that is not a plain name as its repr."""
    return ".".join(
        part if isinstance(part, str) and part.isidentifier() else repr(part) for part in location
    )
