"""Geometry: SO(3)/SE(3) series and maps, the CC segment, the chain, the canonical form."""
