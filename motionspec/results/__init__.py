"""Result files: trajectories (CSV), summary (JSON), the resolved spec, constraint reports."""
