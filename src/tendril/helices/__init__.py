"""Section 3, helices: the helical equilibria and the asymptotic helices of a perversion
(:mod:`.equilibria`), the spring laws (:mod:`.springs`, section 3.3) and the self-contact limits of
helices (:mod:`.contact`, section 3.4 and Appendix A).  Depends on the model only."""

from .equilibria import *  # noqa: F403  (``tendril.helices.asymptotic_helix`` as before the folders)
from .equilibria import __all__ as __all__
