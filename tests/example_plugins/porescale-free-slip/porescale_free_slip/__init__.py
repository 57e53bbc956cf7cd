"""Free-slip solid walls for porescale (boundary ``free_slip_wall``)."""
