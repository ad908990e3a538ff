"""Visualisation of cosim results: the Rerun default blueprint (:mod:`viz.blueprint`) and the
paper's figures drawn from saved runs with matplotlib (:mod:`viz.plots`)."""
