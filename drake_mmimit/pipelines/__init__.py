"""What a user runs once (paper sections II and III, one run each): the scene, babbling,
the teacher's demonstration and the imitation, on the run skeleton of :mod:`.harness`, with
their figures. The paper's repeated experiments and tables are :mod:`drake_mmimit.experiments`."""
