"""Exceptions raised by rustdrops. Every user error is a :class:`RustdropsError`."""

from __future__ import annotations


class RustdropsError(Exception):
    """Base class of all rustdrops errors."""


class ConfigError(RustdropsError, ValueError):
    """A configuration value is missing, of the wrong type or out of range.

    ``key`` names the offending config key.
    """

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


class SimulationError(RustdropsError, RuntimeError):
    """The integration failed; what was sampled before is kept."""


class BlowupError(SimulationError):
    """A field went non-finite or ran away (dt or Pe too large)."""


class EscapeError(SimulationError):
    """A droplet reached the edge of its subdomain (L_sub too small)."""


class CheckpointError(RustdropsError):
    """A checkpoint could not be read or does not match the configuration."""
