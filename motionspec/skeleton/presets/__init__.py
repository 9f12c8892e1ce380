"""Built-in parametric skeletons (registered in the ``motionspec.skeletons`` entry-point group)."""
