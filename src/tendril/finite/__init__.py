"""Finite rods clamped at both ends (planned: issue 9, docs/architecture.md "Adding a problem").

Will hold the clamped problem on [0, L] (boundary conditions for :mod:`tendril.numerics.collocation`),
its solve and continuation in the end distance, force or end rotation (:mod:`tendril.continuation`)
and stability.  Nothing is exported yet."""
