"""What training raises for a user's mistake (a config, a run directory, a recording): the
command line ends with its message and status 2."""


class TrainingError(RuntimeError):
    """A run that cannot start or go on, the message naming the cause and the fix."""
