"""The browser explorer (issue 14): ``tendril explore`` serves a page on 127.0.0.1 where the
perversion, its 3-D rod, the curvature-torsion plane with the ellipse (50) and the contact boundary
(82)-(83), the profiles along s and the perversion spring (60) follow the sliders.

Modules: :mod:`.params` (a view's parameters from the query string, the API's validators, bounded
sizes, presets), :mod:`.compute` (what a view shows, from the public API, with warm starts),
:mod:`.clamped` (the finite rod clamped at both ends, :mod:`tendril.finite`), :mod:`.worker` (the
computing process with the per-request time limit), :mod:`.app` (the Starlette application, request
coalescing), :mod:`.server` (:func:`serve`), ``static/`` (the page; Plotly comes from the installed
``plotly`` package).  The web stack (the ``explore`` extra) loads only inside their functions.
"""

from __future__ import annotations

from .app import make_app as make_app
from .server import serve as serve

__all__ = ["serve", "make_app"]
