"""Runs that the report needs, computed once and returned as plain data.

``validation_case`` (the paper's 4-segment example: the mechanism runs, a beta sweep,
perturbed starts), ``ablations`` (what makes lm work), ``harder_targets`` and
``scales`` (lm in other length units) each solve and return frozen results;
``report_runs.compute`` runs all of them for one study. :mod:`ccik.report` only
reads what they return.
"""
