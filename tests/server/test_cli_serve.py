"""``prfplan serve``'s own errors: one line, exit 2, before anything is started."""

from __future__ import annotations

import importlib.util

import pytest

from prfplan.cli import serve
from prfplan.cli.main import main


def test_a_missing_extra_is_one_line(monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(serve.importlib.util, "find_spec",
                        lambda name: None if name == "uvicorn" else real(name))
    assert main(["serve", "--port", "0"]) == 2
    assert capsys.readouterr().err == (
        "prfplan: error: serve: expected the serve extra (pip install 'prfplan[serve]'), "
        "found uvicorn missing\n")


def test_a_bad_port_is_one_line(capsys):
    assert main(["serve", "--port", "70000"]) == 2
    assert capsys.readouterr().err == "prfplan: error: --port: expected 0..65535, found 70000\n"


def test_bind_listens_or_names_the_taken_port():
    from prfplan.errors import InputError

    sock = serve._bind("127.0.0.1", 0)
    try:
        port = sock.getsockname()[1]
        assert port > 0
        with pytest.raises(InputError, match=f"^--port: expected a free port on 127.0.0.1, "
                           f"found {port} in use"):
            serve._bind("127.0.0.1", port)
    finally:
        sock.close()
