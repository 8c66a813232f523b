# The paper's scene (section III): iCub left arm, one octave C4-C5, left-eye camera.
# Defaults live in code (drake_mmimit/station.py); this file only overrides.
random_seed: 0
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
arm:
  home_deg: [-12.0, 85.0, 60.0, 78.0, 1.0, -27.0, -19.0]
