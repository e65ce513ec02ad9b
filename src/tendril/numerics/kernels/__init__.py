"""Compiled kernels of the numerical methods (:mod:`tendril.numerics`), one module per method:
the right-hand side and first integrals (:mod:`.system`), the DOP853 integrator
(:mod:`.integrator`), the unstable manifold and shooting (:mod:`.manifold`), Gauss collocation
(:mod:`.collocation`, with the clamped rod's intervals linearised many at a time in
:mod:`.batched`, its Newton systems solved on segment nodes by :mod:`.segments` and with a kept factorisation by :mod:`.series`, and evaluated
between its mesh points by :mod:`.evaluation`) and dense output
(:mod:`.dense`).

They are plain Python over NumPy arrays.  Nothing is compiled at import (``import tendril`` stays
light); the first call of any kernel compiles all of them (:mod:`._jit`), or installs the
ahead-of-time module that ``tendril compile`` built (:mod:`._aot`).  Only
:mod:`tendril.numerics` imports this package (a test checks it).
"""

from __future__ import annotations

import importlib.util

#: whether numba is installed (set to False before the first kernel call to run them as Python)
HAVE_NUMBA = importlib.util.find_spec("numba") is not None

from ._jit import compile_all as compile_all  # noqa: E402
from ._jit import jit as jit  # noqa: E402
from .batched import *  # noqa: E402,F403
from .collocation import *  # noqa: E402,F403
from .dense import *  # noqa: E402,F403
from .evaluation import *  # noqa: E402,F403
from .integrator import *  # noqa: E402,F403
from .manifold import *  # noqa: E402,F403
from .segments import *  # noqa: E402,F403
from .series import *  # noqa: E402,F403
from .system import *  # noqa: E402,F403
