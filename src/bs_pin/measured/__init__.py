"""Data from a real axis and what is made of it:

- ``measurements``: the modal table, sensors, shapes and UFF 55/58 FRFs (formats and readers);
- ``ema``: experimental modal analysis of measured FRFs (sdypy-EMA);
- ``calibration``: the joint stiffnesses fitted to measured modes, with statistics;
- ``synthetic``: what a modal test of a known machine would record.
"""
