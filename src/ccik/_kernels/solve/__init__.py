"""One IK solve: the loop, the steps, tasks, limits, restarts, polish and their settings."""
