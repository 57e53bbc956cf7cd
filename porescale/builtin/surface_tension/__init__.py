"""surface_tension."""
