defaults:
  - /schema/backend/replay@_here_

# Recorded episodes served as a backend: backend.path=<recording folder>
name: replay
