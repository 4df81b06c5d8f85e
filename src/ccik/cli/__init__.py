"""The ``ccik`` command line: ``demo``, ``study``, ``report`` and ``bench``."""
