"""Visualisation of cosim results: the Rerun default blueprint ([`viz.blueprint`][viz.blueprint])
and the paper's figures drawn from saved runs with matplotlib ([`viz.plots`][viz.plots])."""
