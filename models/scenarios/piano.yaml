# The paper's scene (section III): iCub left arm, one octave C4-C5, left-eye camera.
# Defaults live in code (drake_mmimit/scenario.py); this file only overrides (here: the same values).
random_seed: 0
plant_config:
  time_step: 0.01
  discrete_contact_approximation: sap
arm:
  home_deg: [-14.0, 85.0, 59.0, 78.0, 1.0, -24.0, -19.0]
