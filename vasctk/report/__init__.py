"""`vasctk report`: turn run directories into markdown, HTML, plots and CSV tables."""

from .build import build_report

__all__ = ["build_report"]
