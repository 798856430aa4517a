# The standard wire with a uniform shaft of 4 mm links, on which the studies in
# docs/results/ not marked "proximal6" (or made on MuJoCo) were measured: about 1.4x slower
# steps than the graded default (`make bench` env) for the same expert reach
# (docs/physics.md, "Longer links behind the distal segment"). Select with
# `backend/wire=uniform` to reproduce those results.
proximal_link_length: 0.0
