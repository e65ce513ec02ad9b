"""Section 2, the model: the rod (:mod:`.rod`), the Kirchhoff equations (22)-(31) with their first
integrals and reversors (:mod:`.kirchhoff`), and what a solution is (:mod:`.solution`).

Imports nothing of tendril above it."""
