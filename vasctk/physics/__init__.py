"""Backends: the thing that moves the wire (a simulator, a recording, or a real robot)."""
