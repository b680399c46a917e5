"""What users run: the paper's experiments (registry, baselines, :func:`RunExperiment`), their
metrics, the fall monitor, standing runs and the identification of Fig. 3; the shipped scenarios
live in ``scenarios/*.yaml``. Built on :func:`coman_drake.diagram.MakeStabilizationDiagram`.
"""
