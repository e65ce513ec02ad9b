"""tendril: static Kirchhoff rods with intrinsic curvature, helices and perversions.

Importing this package loads only NumPy and SciPy; compiled kernels, SymPy, matplotlib and file
formats load in the parts that use them.
"""

from __future__ import annotations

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

__version__ = "0.1.0"
