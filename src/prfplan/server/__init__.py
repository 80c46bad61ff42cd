"""The browser playground (``prfplan serve``, SPEC section 8): a JSON API over the planner
and the simulator, and a single page (vanilla JavaScript, shipped in the package) that
draws them.

:func:`prfplan.server.app.create_app` builds the FastAPI application (FastAPI is imported
there only, so ``import prfplan.server`` costs nothing); :mod:`prfplan.server.work` holds
what the endpoints compute, free of any web framework; :mod:`prfplan.server.limits` the
limits on one request.
"""

from prfplan.server.limits import Limits

__all__ = ["Limits"]
