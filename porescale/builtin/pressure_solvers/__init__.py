"""pressure_solvers."""
