"""An independent, deliberately plain reference model of cosim's co-simulation
(:mod:`tests.reference.model`), written from the paper's equations and the timeline documented
in ``cosim/engine.py``; the tests run the real engine against it."""
