"""The model files of drake_mmimit (package://drake_mmimit/...), shipped in the wheel."""
