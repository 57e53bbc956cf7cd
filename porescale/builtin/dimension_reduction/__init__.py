"""dimension_reduction."""
