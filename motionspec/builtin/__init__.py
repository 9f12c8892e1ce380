"""Built-in cost and constraint plugins, registered through the same entry points as third-party ones."""
