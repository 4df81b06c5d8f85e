"""``ccik view``: an interactive 3-D viewer on viser (the optional extra ``ccik[view]``).

:mod:`ccik.view.geometry` turns configurations into meshes and camera poses (NumPy
only); :mod:`ccik.view.app` is the viser application (imports viser).
"""
