"""An example of a third-party motionspec plugin package (see docs/plugins.md)."""
