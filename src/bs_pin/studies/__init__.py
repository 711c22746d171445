"""The paper's studies and the checks built on the engines, as pure functions over arrays:

- ``paper``: stroke, workpiece-mass, placement and table-surface studies, mass sensitivity;
- ``findings``: the paper's seven findings, each decided by an explicit rule;
- ``placement``: the best place to clamp a workpiece;
- ``crosscheck``: the multibody path against the lumped path;
- ``validation``: the paper's lumped model and the refined screw against the FE model.
"""
