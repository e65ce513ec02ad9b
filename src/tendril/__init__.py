"""tendril: static Kirchhoff rods with intrinsic curvature, helices and perversions.

Importing this package loads only NumPy and SciPy; compiled kernels, SymPy, matplotlib and file
formats load in the parts that use them.
"""

from __future__ import annotations

__version__ = "0.1.0"

from ._validate import ConvergenceError as ConvergenceError
from ._validate import ParameterError as ParameterError
from .export import export_obj as export_obj
from .export import export_stl as export_stl
from .export import export_vtp as export_vtp
from .frame import HelixOrbit as HelixOrbit
from .frame import Shape as Shape
from .frame import rod_shape as rod_shape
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
from .mesh import TubeMesh as TubeMesh
from .mesh import tube_mesh as tube_mesh
from .normal_form import ApproximatePerversion as ApproximatePerversion
from .normal_form import ConvergenceStudy as ConvergenceStudy
from .normal_form import NormalFormCoefficients as NormalFormCoefficients
from .normal_form import approximate_perversion as approximate_perversion
from .normal_form import convergence_study as convergence_study
from .normal_form import normal_form_coefficients as normal_form_coefficients
from .orbit import RodOrbit as RodOrbit
from .rod import CrossSection as CrossSection
from .rod import Rod as Rod
from .rod import Scales as Scales
from .rod_contact import SelfIntersection as SelfIntersection
from .rod_contact import Thickness as Thickness
from .rod_contact import first_self_intersection as first_self_intersection
from .rod_contact import max_diameter as max_diameter
