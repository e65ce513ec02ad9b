"""The 3-D rod: directors and centerline (:mod:`.frame`), thickness and self-contact along a rod
(:mod:`.thickness`), tube meshes (:mod:`.mesh`) and files (:mod:`.export`).

Geometry reads any :class:`tendril.model.solution.RodSolution` and depends on the model only."""
