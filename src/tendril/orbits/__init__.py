"""Section 7, the orbit results: the result base (:mod:`.base`), the helices as constant orbits
(:mod:`.helix`), the perversion (:mod:`.perversion`), its family (:mod:`.family`), the other
connections (:mod:`.connections`) and periodic chains of perversions (:mod:`.periodic`)."""
