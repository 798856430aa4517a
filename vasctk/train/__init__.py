"""Training: the trainer (async actor and learner, sync, Ray), checkpoints, metrics and the
experiment trackers."""
