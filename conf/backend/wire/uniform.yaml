# The standard wire with a uniform shaft of 4 mm links: the default of sessions 1-16, on which
# the results in docs/results/ not marked "proximal6" or later were measured. 1.44x slower
# steps than the graded default (`make bench` env, session 17) for the same expert reach
# (docs/physics.md, "Longer links behind the distal segment"). Select with
# `backend/wire=uniform` to reproduce those results.
proximal_link_length: 0.0
