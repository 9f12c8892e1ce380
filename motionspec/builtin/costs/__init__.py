"""Built-in cost terms."""
