defaults:
  - replay_schema

# Recorded episodes served as a backend: backend.path=<recording folder>
name: replay
