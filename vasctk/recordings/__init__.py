"""Recordings: a versioned on-disk format, recording through the env, the replay backend."""

from .format import FORMAT_VERSION, Recording, RecordingError, RecordingWriter

__all__ = ["FORMAT_VERSION", "Recording", "RecordingError", "RecordingWriter"]
