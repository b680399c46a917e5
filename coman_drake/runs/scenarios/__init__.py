"""The paper's experiments as YAML scenarios (read with coman_drake.runs.experiments.LoadExperiment)."""
