"""``prfplan serve``: the browser playground and its JSON API (SPEC section 8)."""

from __future__ import annotations

import argparse
import errno
import importlib.util
import socket
import sys

from prfplan.cli.args import EXIT_OK, non_negative_int


def serve_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only; "
                   "0.0.0.0 opens the playground to the network)")
    p.add_argument("--port", type=non_negative_int, default=8000,
                   help="TCP port (default 8000; 0 picks a free one)")


def _require_extra() -> None:
    from prfplan.errors import InputError

    missing = [m for m in ("fastapi", "uvicorn") if importlib.util.find_spec(m) is None]
    if missing:
        raise InputError("serve: expected the serve extra (pip install 'prfplan[serve]'), "
                         f"found {', '.join(missing)} missing")


def _bind(host: str, port: int) -> socket.socket:
    """A listening socket on ``host:port``, or a one-line error (port taken, bad host)."""
    from prfplan.errors import InputError

    if port > 65535:
        raise InputError(f"--port: expected 0..65535, found {port}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise InputError(f"--host: expected an address of this machine, found {host!r} "
                         f"({exc.strerror})") from None
    family, kind, proto, _name, address = infos[0]
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(address)
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            raise InputError(f"--port: expected a free port on {host}, found {port} in use "
                             "(another server? try --port 0)") from None
        raise InputError(f"--host/--port: expected an address to listen on, found "
                         f"{host}:{port} ({exc.strerror})") from None
    sock.listen(128)
    return sock


def run_serve(args: argparse.Namespace) -> int:
    _require_extra()
    sock = _bind(args.host, args.port)
    import uvicorn

    from prfplan.server.app import create_app

    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    print(f"prfplan playground on http://{shown}:{port}/  (API docs /docs; Ctrl-C stops)",
          file=sys.stderr, flush=True)
    config = uvicorn.Config(create_app(), log_level="warning", lifespan="on")
    server = uvicorn.Server(config)
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
    return EXIT_OK
