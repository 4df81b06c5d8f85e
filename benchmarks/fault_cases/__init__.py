"""The fault campaign's parts (``benchmarks/fault_campaign.py`` runs them): one module per
category of faults, the forked children they run in, the outcomes and their table."""
