"""The plant's own error class.

``plant/`` is pure physics and never imports ``hil``, so it cannot raise ``hil.errors.ConfigError``.
A bad vehicle file raises :class:`PlantConfigError` instead, whose message is one line naming the
file, the key and the problem; the bench wraps it into its own error tree.
"""

from __future__ import annotations

__all__ = ["PlantConfigError"]


class PlantConfigError(ValueError):
    """A vehicle parameter file (or a plant setting such as the step size) is invalid."""
