"""tendril: static Kirchhoff rods with intrinsic curvature, helices and perversions.

Importing this package loads only NumPy and SciPy's small parts: the model, the helices and the
parameters load at once; the solvers, the 3-D rod, the normal forms, figures and exports load on
first use of one of their names (PEP 562), and compiled kernels, SymPy, matplotlib and file-format
libraries load only inside the functions that use them.
"""

from __future__ import annotations

import importlib
import types
from typing import Any

__version__ = "0.1.0"

from ._validate import ConvergenceError as ConvergenceError
from ._validate import ParameterError as ParameterError
from .helices import Helix as Helix
from .helices import T_star as T_star
from .helices import asymptotic_helix as asymptotic_helix
from .helices import helix_state as helix_state
from .kirchhoff import R1 as R1
from .kirchhoff import R1R2 as R1R2
from .kirchhoff import R2 as R2
from .kirchhoff import first_integrals as first_integrals
from .kirchhoff import jacobian as jacobian
from .kirchhoff import rhs as rhs
from .orbit import RodOrbit as RodOrbit
from .rod import CrossSection as CrossSection
from .rod import Rod as Rod
from .rod import Scales as Scales

#: public names that load their module on first access
_LAZY: dict[str, str] = {
    "Connection": "connections",
    "find_connections": "connections",
    "export_obj": "export",
    "export_stl": "export",
    "export_vtp": "export",
    "Family": "family",
    "perversion_family": "family",
    "FigureUnavailable": "figures",
    "make_figures": "figures",
    "HelixOrbit": "frame",
    "Shape": "frame",
    "rod_shape": "frame",
    "TubeMesh": "mesh",
    "tube_mesh": "mesh",
    "ApproximatePerversion": "normal_form",
    "ConvergenceStudy": "normal_form",
    "NormalFormCoefficients": "normal_form",
    "approximate_perversion": "normal_form",
    "convergence_study": "normal_form",
    "normal_form_coefficients": "normal_form",
    "PeriodicChain": "periodic",
    "periodic_chain": "periodic",
    "periodic_chains": "periodic",
    "Perversion": "perversion",
    "PerversionDiagnostics": "perversion",
    "solve_perversion": "perversion",
    "SelfIntersection": "rod_contact",
    "Thickness": "rod_contact",
    "first_self_intersection": "rod_contact",
    "max_diameter": "rod_contact",
}

__all__ = sorted([*(n for n, v in globals().items()
                    if not n.startswith("_") and n not in ("annotations", "importlib", "types", "Any")
                    and not isinstance(v, types.ModuleType)),
                  *_LAZY])


#: task modules reachable as attributes (``tendril.springs.perversion_spring_tension``)
_SUBMODULES = ("springs", "contact", "shooting", "collocation", "zeta3", "symbolic", "figures", "plotting",
               "frame", "mesh", "export", "rod_contact", "normal_form", "perversion", "family", "connections",
               "periodic")


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'tendril' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
