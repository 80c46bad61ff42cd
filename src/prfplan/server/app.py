"""The playground's web application (FastAPI): the JSON API, the page, the API docs.

Endpoints (``docs/PLAYGROUND.md`` has the details)::

    GET  /                      the playground page (static files shipped in the package)
    GET  /api/examples          the bundled examples
    GET  /api/examples/{name}   one example as scenario JSON
    POST /api/plan              plan a scenario          -> the `prfplan plan --json` object
    POST /api/simulate          simulate a scenario      -> the `prfplan simulate --json` object
    POST /api/vprf              fault nodes, V-PRF pages and sorted vector of a small scenario
    POST /api/map               read a map (upload or bundled) for drawing
    GET  /openapi.json, /docs   the OpenAPI schema and an offline page that lists it

Errors are ``{"error": "one line"}`` with a 4xx status: 400 bad input (the CLI's message),
404 unknown example, 413 too large (body, grid, map), 422 bad query parameter; 504 when the
work took longer than the time limit.
"""

from __future__ import annotations

import json
import threading
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from importlib import resources
from pathlib import Path
from typing import Any, Literal, TypeVar

import anyio
import anyio.to_thread
from fastapi import FastAPI, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException

from prfplan.errors import InputError, LimitError, PrfError
from prfplan.io import compact_json
from prfplan.server.limits import Limits, check_body_size
from prfplan.server.work import (
    NotFound,
    PlanQuery,
    SimulateQuery,
    compute_plan,
    compute_simulation,
    example_document,
    list_examples,
    map_document,
    plan_document,
    plan_export,
    simulation_document,
    simulation_export,
    vprf_document,
)

STATIC = Path(str(resources.files("prfplan") / "server" / "static"))

T = TypeVar("T")
Format = Literal["json", "csv", "nav_path"]
_MEDIA = {"csv": ("text/csv", "csv"), "nav_path": ("application/yaml", "yaml")}

_SCENARIO_BODY = {
    "requestBody": {
        "required": True,
        "content": {"application/json": {"schema": {
            "type": "object",
            "description": "A scenario (the YAML schema of SPEC section 3 as JSON), or "
                           "{\"scenario\": {...}, \"files\": {NAME: BASE64}} with uploaded "
                           "map files that the scenario's `map` names.",
        }}},
    }
}


class Timeout(PrfError):
    """The work of a request took longer than the limit."""


def _error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


def _status_of(exc: PrfError) -> int:
    if isinstance(exc, NotFound):
        return 404
    if isinstance(exc, LimitError):
        return 413
    if isinstance(exc, Timeout):
        return 504
    return 400


def _validation_message(exc: RequestValidationError) -> str:
    errors = exc.errors()
    if not errors:  # pragma: no cover - FastAPI always lists one
        return "request: invalid"
    first = errors[0]
    loc = [str(p) for p in first.get("loc", ()) if p not in ("query", "path", "body")]
    name = ".".join(loc) or "request"
    found = first.get("input")
    return f"{name}: {first.get('msg', 'invalid')}, found {found!r}"


async def read_json(request: Request, limits: Limits) -> Any:
    """The request body as JSON, refused (:class:`LimitError`) past ``max_body_bytes``
    while it is read, and (:class:`InputError`) when it is not JSON."""
    length = request.headers.get("content-length", "")
    if length.isdigit():
        check_body_size(int(length), limits.max_body_bytes)
    chunks: list[bytes] = []
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        check_body_size(size if size <= limits.max_body_bytes else limits.max_body_bytes + 1,
                        limits.max_body_bytes)
        chunks.append(chunk)
    raw = b"".join(chunks)
    if not raw.strip():
        raise InputError("request body: expected a JSON document, found nothing")
    try:
        return json.loads(raw)
    except json.JSONDecodeError as exc:
        raise InputError(f"request body: expected JSON, found {exc.msg} at line {exc.lineno} "
                         f"column {exc.colno}") from None
    except UnicodeDecodeError:
        raise InputError("request body: expected UTF-8 JSON, found undecodable bytes") from None
    except RecursionError:
        raise InputError("request body: expected JSON, found nesting too deep") from None


class OffLoop:
    """Runs a request's work in a worker thread, so that the event loop keeps serving: at
    most ``limits.workers`` at a time, given up (:class:`Timeout`) after
    ``limits.max_seconds`` including the wait for a worker.  A thread cannot be killed: a
    plan given up on finishes in the background; a simulation stops at its next camera
    frame (its ``cancel`` event is set)."""

    def __init__(self, limits: Limits) -> None:
        self.limits = limits
        self._limiter: anyio.CapacityLimiter | None = None

    async def __call__(self, work: Callable[[], T], cancel: threading.Event | None = None) -> T:
        if self._limiter is None:  # made inside the event loop, on first use
            self._limiter = anyio.CapacityLimiter(self.limits.workers)
        try:
            with anyio.fail_after(self.limits.max_seconds):
                return await anyio.to_thread.run_sync(work, abandon_on_cancel=True,
                                                      limiter=self._limiter)
        except TimeoutError:
            if cancel is not None:
                cancel.set()
            raise Timeout(f"request: expected work done within {self.limits.max_seconds:g} s "
                          "(the server's limit), found it still running") from None


def create_app(limits: Limits | None = None, warm: bool = True) -> FastAPI:
    """The playground application; ``warm`` compiles the numba kernels at start-up (on a
    cold cache) so that the first plan is not slowed down by compilation."""
    limits = limits or Limits()

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        if warm:
            await anyio.to_thread.run_sync(_warm_kernels)
        yield

    from prfplan import __version__

    app = FastAPI(title="prfplan playground", summary="Plan and simulate in the browser",
                  version=__version__, docs_url=None, redoc_url=None, lifespan=lifespan)
    app.state.limits = limits
    off_loop = OffLoop(limits)
    _add_error_handlers(app)
    _add_pages(app)
    _add_examples(app)
    _add_plan(app, off_loop)
    _add_simulate(app, off_loop)
    _add_views(app, off_loop)
    return app


def _add_examples(app: FastAPI) -> None:
    @app.get("/api/examples", summary="The bundled examples")
    async def examples() -> list[dict[str, Any]]:
        return list_examples()

    @app.get("/api/examples/{name}", summary="One bundled example as scenario JSON")
    async def example(name: str) -> dict[str, Any]:
        return example_document(name)


def _add_plan(app: FastAPI, off_loop: OffLoop) -> None:
    limits = off_loop.limits

    @app.post("/api/plan", summary="Plan a scenario (the `prfplan plan --json` object)",
              openapi_extra=_SCENARIO_BODY)
    async def plan(request: Request,
                   method: Literal["auto", "enumerate", "dp"] = "auto",
                   objective: str = Query("vertices", description="vertices, clearance, "
                                          "length, time or genetic"),
                   moves: Literal["binomial", "multinomial"] = "binomial",
                   curve: Literal["auto", "bezier", "bspline", "smooth"] = "auto",
                   legs: Literal["auto", "manhattan", "optimal"] = "auto",
                   max_candidates: int | None = None,
                   start: str | None = Query(None, description="X,Y[,YAW] (m, rad)"),
                   goal: str | None = Query(None, description="X,Y[,YAW] (m, rad)"),
                   trajectory: bool = False,
                   pieces: bool = Query(False, description="add each curve piece's control "
                                        "points: pieces [[[x, y], ...], ...]"),
                   format: Format = "json") -> Response:
        data = await read_json(request, limits)
        query = PlanQuery(method, objective, moves, curve, legs, max_candidates, start, goal,
                          trajectory, pieces)
        outcome = await off_loop(lambda: compute_plan(data, query, limits))
        if format == "json":
            return _cli_json(plan_document(outcome))
        return _download(plan_export(outcome, format), format, "plan")


def _add_simulate(app: FastAPI, off_loop: OffLoop) -> None:
    limits = off_loop.limits

    @app.post("/api/simulate", summary="Simulate a scenario (the `prfplan simulate --json` "
              "object)", openapi_extra=_SCENARIO_BODY)
    async def simulate(request: Request,
                       dt: float = Query(0.02, description="control period (s)"),
                       controller: str = "kanayama",
                       camera: bool = True,
                       start: str | None = Query(None, description="X,Y (m)"),
                       goal: str | None = Query(None, description="X,Y (m)"),
                       plans: bool = Query(False, description="add each path the robot set "
                                           "out on: plans [{t, path}]"),
                       format: Format = "json") -> Response:
        data = await read_json(request, limits)
        query = SimulateQuery(dt, controller, camera, start, goal, plans)
        cancel = threading.Event()  # set on a time-out: the abandoned simulation stops
        result = await off_loop(lambda: compute_simulation(data, query, limits, cancel),
                                cancel)
        if format == "json":
            return _cli_json(simulation_document(result, plans))
        return _download(simulation_export(result, format), format, "simulation")


def _add_views(app: FastAPI, off_loop: OffLoop) -> None:
    limits = off_loop.limits

    @app.post("/api/vprf", summary="OB-PRF fault nodes and the V-PRF of a small scenario",
              openapi_extra=_SCENARIO_BODY)
    async def vprf(request: Request) -> dict[str, Any]:
        data = await read_json(request, limits)
        return await off_loop(lambda: vprf_document(data, limits))

    @app.post("/api/map", summary="Read a map (uploaded or bundled) for drawing")
    async def read_map(request: Request) -> dict[str, Any]:
        data = await read_json(request, limits)
        return await off_loop(lambda: map_document(data, limits))


def _cli_json(document: dict[str, Any]) -> Response:
    """``document`` as the CLI's ``--json`` writes it (floats rounded to 1e-9)."""
    return Response(compact_json(document), media_type="application/json")


def _download(text: str, fmt: str, stem: str) -> Response:
    media, suffix = _MEDIA[fmt]
    return PlainTextResponse(text, media_type=media, headers={
        "Content-Disposition": f'attachment; filename="{stem}.{suffix}"'})


def _add_error_handlers(app: FastAPI) -> None:
    async def prf_error(_request: Request, exc: Exception) -> JSONResponse:
        assert isinstance(exc, PrfError)
        return _error(_status_of(exc), str(exc))

    async def validation_error(_request: Request, exc: Exception) -> JSONResponse:
        assert isinstance(exc, RequestValidationError)
        return _error(422, _validation_message(exc))

    async def http_error(_request: Request, exc: Exception) -> JSONResponse:
        assert isinstance(exc, StarletteHTTPException)
        return _error(exc.status_code, str(exc.detail))

    app.add_exception_handler(PrfError, prf_error)
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(StarletteHTTPException, http_error)


def _add_pages(app: FastAPI) -> None:
    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(STATIC / "index.html", media_type="text/html")

    @app.get("/docs", include_in_schema=False)
    async def docs() -> FileResponse:
        return FileResponse(STATIC / "docs.html", media_type="text/html")


def _warm_kernels() -> None:
    """Compile (cold cache) or load (warm cache) the numba kernels and plan a tiny grid."""
    import numpy as np

    from prfplan.engine.warmup import kernel_cache_is_cold, warm_up
    from prfplan.grid.lattice import Grid
    from prfplan.planner import plan

    if kernel_cache_is_cold():
        warm_up()
    plan(Grid.from_occupancy(np.zeros((3, 3), bool)), (0.0, 0.0), (2.0, 2.0))
