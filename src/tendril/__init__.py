"""tendril: static Kirchhoff rods with intrinsic curvature, helices and perversions.

Layout (the paper's chapters plus what we add; ``docs/architecture.md`` has the picture):

=================  ==========================================================================
``model/``         section 2: Rod, the Kirchhoff equations, RodSolution
``helices/``       section 3: helices and asymptotic helices, springs, self-contact of helices
``normal_forms/``  sections 4-6: centre manifold, normal forms, zeta^3
``numerics/``      section 7, methods only: kernels, manifold chart, shooting, collocation, BCs, dense output
``continuation/``  following solutions in a parameter: natural, pseudo-arclength, Branch, special points
``geometry/``      frames and centerlines, thickness and contact along a rod, meshes, export
``orbits/``        section 7, results: perversion, family, connections, periodic chains
``figures/``       the paper's figures by section; ``plotting`` (Axes in, Axes out)
``finite/``        finite rods clamped at both ends; ``explore/``: the browser explorer (``tendril explore``);
                   ``sweep/``: parameter sweeps on Dask, stored as xarray datasets in Zarr
``cli.py``         the command line, with one module per command in ``_cli/``
=================  ==========================================================================

Dependency rule (checked by ``tests/test_architecture.py``): ``_validate``, ``_io``, ``_frozen`` and
``_version`` import nothing of ours; ``model`` imports only those; ``helices`` the model;
``geometry`` only the model; ``numerics`` the model and helices, and it alone imports the compiled
kernels; ``continuation`` only ``_validate`` (it knows nothing of rods); ``orbits`` everything
below it; ``normal_forms`` and ``finite`` everything below them, orbits included (the normal-form
orbits are orbit results, and the convergence study compares them with the numerical perversion);
nothing imports ``figures`` or the CLI except the CLI (and ``explore``).  No import circles.

Importing this package loads only NumPy and SciPy's small parts: the model, the helices and the
parameters load at once; the solvers, the 3-D rod, the normal forms, figures and exports load on
first use of one of their names (PEP 562), and compiled kernels, SymPy, matplotlib and file-format
libraries load only inside the functions that use them.  The module paths of earlier versions
(``tendril.frame``, ``tendril.shooting``, ...) keep working: :data:`_MOVED` maps each to its new
home, and importing the old path gives the very same module object.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import types
from typing import Any

from ._validate import ConvergenceError as ConvergenceError
from ._validate import ParameterError as ParameterError
from ._validate import Status as Status
from ._version import __version__ as __version__
from .helices.equilibria import Helix as Helix
from .helices.equilibria import T_star as T_star
from .helices.equilibria import asymptotic_helix as asymptotic_helix
from .helices.equilibria import helix_state as helix_state
from .model.kirchhoff import R1 as R1
from .model.kirchhoff import R1R2 as R1R2
from .model.kirchhoff import R2 as R2
from .model.kirchhoff import first_integrals as first_integrals
from .model.kirchhoff import jacobian as jacobian
from .model.kirchhoff import rhs as rhs
from .model.rod import CrossSection as CrossSection
from .model.rod import Rod as Rod
from .model.rod import Scales as Scales
from .model.solution import RodSolution as RodSolution

#: public names that load their module on first access
_LAZY: dict[str, str] = {
    "RodOrbit": "orbits.base",
    "Connection": "orbits.connections",
    "find_connections": "orbits.connections",
    "export_obj": "geometry.export",
    "export_stl": "geometry.export",
    "export_vtp": "geometry.export",
    "export_vtu": "geometry.export",
    "Family": "orbits.family",
    "perversion_family": "orbits.family",
    "FigureUnavailable": "figures",
    "make_figures": "figures",
    "HelixOrbit": "orbits.helix",
    "Shape": "geometry.frame",
    "rod_shape": "geometry.frame",
    "TubeMesh": "geometry.mesh",
    "tube_mesh": "geometry.mesh",
    "ApproximatePerversion": "normal_forms.reduction",
    "ConvergenceStudy": "normal_forms.reduction",
    "NormalFormCoefficients": "normal_forms.reduction",
    "approximate_perversion": "normal_forms.reduction",
    "convergence_study": "normal_forms.reduction",
    "normal_form_coefficients": "normal_forms.reduction",
    "PeriodicChain": "orbits.periodic",
    "periodic_chain": "orbits.periodic",
    "periodic_chains": "orbits.periodic",
    "Perversion": "orbits.perversion",
    "PerversionDiagnostics": "orbits.perversion",
    "solve_perversion": "orbits.perversion",
    "SelfIntersection": "geometry.thickness",
    "Thickness": "geometry.thickness",
    "first_self_intersection": "geometry.thickness",
    "max_diameter": "geometry.thickness",
    "Branch": "continuation",
    "spectrum_transitions": "helices.equilibria",
    "spectrum_ranges": "helices.equilibria",
    "ClampedRod": "finite",
    "ClampedSolution": "finite",
    "critical_tensions": "finite",
    "solve_clamped": "finite",
    "force_extension": "finite",
    "quasistatic": "finite",
}

#: module paths of earlier versions -> the module(s) its contents live in now.  One target: the old
#: path is that very module object; several: a module that forwards attribute reads to them in order.
_MOVED: dict[str, tuple[str, ...]] = {
    "rod": ("model.rod",), "kirchhoff": ("model.kirchhoff",), "orbit": ("orbits.base", "model.solution"),
    "helices": ("helices.equilibria",), "springs": ("helices.springs",), "contact": ("helices.contact",),
    "symbolic": ("normal_forms.symbolic",), "_normal_form_generated": ("normal_forms._generated",),
    "normal_form": ("normal_forms.reduction",), "zeta3": ("normal_forms.zeta3",),
    "_kernels": ("numerics.kernels",), "shooting": ("numerics.shooting",),
    "collocation": ("numerics.collocation",),
    "frame": ("geometry.frame", "orbits.helix"), "rod_contact": ("geometry.thickness",),
    "mesh": ("geometry.mesh",), "export": ("geometry.export",), "perversion": ("orbits.perversion",),
    "family": ("orbits.family",), "connections": ("orbits.connections",), "periodic": ("orbits.periodic",),
    "plotting": ("figures.plotting",),
}

__all__ = sorted([*(n for n, v in globals().items()
                    if not n.startswith("_") and n not in ("annotations", "importlib", "sys", "types", "Any")
                    and not isinstance(v, types.ModuleType)),
                  *_LAZY])

#: submodules reachable as attributes (``tendril.springs.perversion_spring_tension``)
_SUBMODULES = (*_MOVED, "figures", "continuation", "model", "helices", "normal_forms", "numerics",
               "geometry", "orbits", "finite", "explore", "sweep")


class _MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Import ``tendril.<old path>`` from where it moved (:data:`_MOVED`).  Hand-written: the import
    system has no alias mechanism, and thin re-exporting files would hide the private names that
    scripts use and split the module state that they set."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> importlib.machinery.ModuleSpec | None:
        head, _, old = fullname.partition(".")
        if head != __name__ or old not in _MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        targets = [importlib.import_module(f"{__name__}.{t}") for t in _MOVED[spec.name.partition(".")[2]]]
        if len(targets) == 1:
            self._own_spec = targets[0].__spec__  # the import system overwrites it with the alias's
            return targets[0]
        forward = types.ModuleType(spec.name, f"Moved: the contents of {', '.join(t.__name__ for t in targets)}.")

        def read(name: str) -> Any:
            for t in targets:
                if hasattr(t, name):
                    return getattr(t, name)
            raise AttributeError(f"module {spec.name!r} has no attribute {name!r}")

        forward.__getattr__ = read  # type: ignore[method-assign]
        forward.__dir__ = lambda: sorted({n for t in targets for n in dir(t)})  # type: ignore[method-assign]
        self._own_spec = None
        return forward

    def exec_module(self, module: types.ModuleType) -> None:
        """Nothing to run (the target was executed when it was imported); give it back its own spec."""
        if self._own_spec is not None:
            module.__spec__ = self._own_spec


if not any(isinstance(f, _MovedModules) for f in sys.meta_path):
    sys.meta_path.append(_MovedModules())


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
