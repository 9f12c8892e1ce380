"""Reference data files (see README.md for provenance and licences)."""
