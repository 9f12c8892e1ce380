"""The task spec language: YAML with line numbers, pydantic models, diagnostics, JSON Schema."""
