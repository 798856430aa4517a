# An angled tip ("hockey stick") that reaches across the lumen: the 55° bend sits at the first
# tip joint and 9 mm of straight links follow (3 mm roll segment + 3 × 3 mm), longer than the
# vessels are wide, so the wall holds the tip pressed flat and it springs into an ostium it
# passes. The bend lies in the plate (tip_model=planar): the robot's roll sets it to
# 55° × cos(roll), so one roll points it left, right or straight ahead. Side branches off a
# vessel that goes on are entered at 30° to 90° (docs/physics.md, "An angled tip").
# 24 substeps: at 12 the long tip wedged across fig8's winding trunk made the solver fling the
# wire in 5 of 8 expert episodes.
# The robot stalls at 2e-3 N (about 3 × env.force_threshold; the standard wire's robot
# pushes up to 0.5 N). Measured against 0.5 N (docs/physics.md, "A robot that stalls"): the
# expert enters side branches at 30/45/60/90° in 4/4/4/4 of 4 episodes (1/4/4/0), and on
# sharp-cornered masks no wire point gets further than 2.9 mm beyond the lumen (23.7 mm,
# a jammed shaft pushed through a wall).
# A uniform shaft of 4 mm links: with 6 mm links behind the distal 30 mm (the standard
# wire's graded shaft) it enters side branches in fewer than half the episodes
# (docs/physics.md, "Longer links behind the distal segment").
# Select with `backend/wire=angled`.
tip_model: planar
tip_shape: angled
tip_links: 4
tip_link_length: 3.0
tip_angle_deg: 55.0
tip_max_torque: 3000.0
substeps: 24
robot_max_force: 2000.0
proximal_link_length: 0.0
