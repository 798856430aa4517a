# The default wire (WireParams' defaults, vasctk/physics/pybullet_backend.py): a 45° tip bent
# over 2 × 1.5 mm links on a roll joint, flattened by the plate's floor and ceiling; a graded
# shaft of 4 mm links over its floppy distal 30 mm and 6 mm links behind them
# (`backend/wire=uniform` is the all-4 mm shaft; docs/results/history.md says which
# studies used which).
# Enters Y forks; a side branch off a vessel that goes on hardly ever (`backend/wire=angled`
# does, docs/physics.md).
# `backend.wire.wall_limit_mm=0.2` holds the robot at the walls: a step that
# takes a wire point further than 0.2 mm beyond the lumen is rerun with the push held, then
# with the robot still (docs/physics.md, "Walls that hold"). Off by default: it cost the
# short fork_state learner.
