"""mkdocs hook: show Sphinx cross-reference roles of the package's docstrings as code.

The docstrings use reST roles (``:class:`~prfplan.grid.Grid```); mkdocstrings renders them
as the role name followed by code.  This hook turns ``:class:<code>~a.b.C</code>`` into
``<code>C</code>`` (``~`` keeps the last name, as Sphinx does) and drops the role elsewhere.
"""

from __future__ import annotations

import re

_ROLE = re.compile(
    r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj|const):<code>(~?)([^<]*)</code>")


def _short(match: re.Match[str]) -> str:
    tilde, target = match.groups()
    return f"<code>{target.rsplit('.', 1)[-1] if tilde else target}</code>"


def on_page_content(html: str, **kwargs: object) -> str:
    return _ROLE.sub(_short, html)
