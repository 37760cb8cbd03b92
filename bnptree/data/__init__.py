"""Data: synthetic sets (the articulated arm) and, later, loaders for real recordings."""

from .synthetic import articulated_arm

__all__ = ["articulated_arm"]
