"""contact_line."""
