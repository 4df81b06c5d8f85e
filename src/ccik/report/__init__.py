"""``ccik report``: the paper's figures regenerated from stored results, and the claims table."""
