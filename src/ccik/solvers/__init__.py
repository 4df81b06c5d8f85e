"""IK solvers: the method registry, options, results and the solve entry points."""
