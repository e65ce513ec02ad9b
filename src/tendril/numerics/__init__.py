"""Section 7, the numerical methods, with no result types in them: compiled kernels by method
(:mod:`.kernels`), the invariant subspaces and unstable-manifold chart at a helix (:mod:`.manifold`),
reversible shooting (:mod:`.shooting`), Gauss collocation with boundary conditions passed in
(:mod:`.collocation`, :mod:`.bc`) and the one dense output of stored orbits (:mod:`.dense`).

The compiled kernels are imported by this package only."""
