# The wire every result in docs/results/ was made with: a 45° tip bent over 2 × 1.5 mm links
# on a roll joint, flattened by the plate's floor and ceiling (WireParams' defaults,
# vasctk/physics/pybullet_backend.py). Enters Y forks; a side branch off a vessel that goes on
# in at most half the attempts at 30-45° and not at 60-90° (docs/physics.md).
