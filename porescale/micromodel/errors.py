"""The error of an impossible or invalid micro-model geometry request."""

from __future__ import annotations

from porescale.errors import ConfigError


class GeometryError(ConfigError):
    """An impossible or invalid geometry request; ``field`` names the parameter at fault."""

    def __init__(self, field_name: str, message: str):
        self.field = field_name
        self.message = message
        super().__init__([f"{field_name}: {message}"])
