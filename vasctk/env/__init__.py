"""The guidewire-navigation environment, composed from small parts.

phantom (geometry) → backend (moves the wire) → tracking (where the tip is on the path) →
observation, reward, termination. The env never knows which backend is behind it.
"""
