"""Drivers of the kernels for Python: one target through flat buffers, batches, FK and SE(3)."""
