# The standard wire with a uniform shaft of 4 mm links: the default until 2026-12-18, on which
# the results in docs/results/ not marked "proximal6" or later were measured. 1.44x slower
# steps than the graded default (`make bench` env, 2026-12-18) for the same expert reach
# (docs/physics.md, "Longer links behind the distal segment"). Select with
# `backend/wire=uniform` to reproduce those results.
proximal_link_length: 0.0
