"""The phase graph: edges between phase ends, solve order, timeline, stitching."""
