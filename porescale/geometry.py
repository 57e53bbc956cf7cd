"""Particle lattices and simple geometries."""

from __future__ import annotations

import numpy as np


def square_lattice(lo, hi, dx: float) -> np.ndarray:
    """Points at the centres of the dx x dx cells that tile the box [lo, hi] (n, 2)."""
    nx = max(int(round((hi[0] - lo[0]) / dx)), 1)
    ny = max(int(round((hi[1] - lo[1]) / dx)), 1)
    x = lo[0] + (np.arange(nx) + 0.5) * dx
    y = lo[1] + (np.arange(ny) + 0.5) * dx
    xx, yy = np.meshgrid(x, y, indexing="xy")
    return np.column_stack([xx.ravel(), yy.ravel()])


def disk_lattice(center, radius: float, dx: float) -> np.ndarray:
    """Square-lattice points (cell centres) inside a disk."""
    c = np.asarray(center, dtype=float)
    pts = square_lattice(c - radius, c + radius, dx)
    return pts[np.sum((pts - c) ** 2, axis=1) < radius * radius]


def jittered(points: np.ndarray, dx: float, amplitude: float = 0.2, seed: int = 0) -> np.ndarray:
    """Points moved by a uniform random offset of at most ``amplitude * dx`` per coordinate."""
    rng = np.random.default_rng(seed)
    return points + rng.uniform(-amplitude * dx, amplitude * dx, size=points.shape)


def spacings_across(width: float, dx: float, min_count: int = 2, hint: str = "") -> int:
    """The whole number of spacings dx across ``width``; a ConfigError on ``resolution.dx`` when dx
    does not divide it (walls must sit on the lattice) or gives fewer than ``min_count``."""
    n = int(round(width / dx))
    if n < min_count or abs(n * dx - width) > 1e-6 * width:
        from porescale.errors import ConfigError

        raise ConfigError([f"resolution.dx: {dx:g} m does not divide the width {width:g} m into whole spacings "
                           f"(width/dx = {width / dx:.6g}); use dx = width/N{hint}"])
    return n


def check_wall_layers(layers: int, dx: float, support: float) -> None:
    """A ConfigError on ``scene.params.wall_layers`` when the layers do not cover the kernel support."""
    if layers * dx < support * (1.0 - 1e-9):
        import math

        from porescale.errors import ConfigError

        raise ConfigError([f"scene.params.wall_layers: {layers} layers ({layers * dx:g} m) do not cover the "
                           f"kernel support {support:g} m; need {math.ceil(support / dx - 1e-9)}"])
