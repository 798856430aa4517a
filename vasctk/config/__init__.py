"""Structured config schemas (dataclasses registered in Hydra's ConfigStore)."""
