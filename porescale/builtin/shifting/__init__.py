"""shifting."""
