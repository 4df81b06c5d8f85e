"""``ccik bench``: speed of the compiled engine against a plain NumPy implementation."""
