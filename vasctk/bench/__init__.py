"""`make bench`: performance figures of the simulator and the learner (not timed tests)."""
