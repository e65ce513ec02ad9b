"""Sections 4-6, the centre-manifold reduction and normal forms: the SymPy derivation
(:mod:`.symbolic`, which writes :mod:`._generated`), the coefficients and approximate perversions
(:mod:`.reduction`) and the zeta^3 normal form (:mod:`.zeta3`).  Numerical modules never import
SymPy; only :mod:`.symbolic` does."""
