"""Benchmarks the community scores balance on: the Eurobench COMTEST bench
(:mod:`coman_drake.bench.comtest`). Above :mod:`coman_drake.runs` and
:mod:`coman_drake.analysis` (it uses both: the trials run through the sweep machinery, the
prediction comes from the linearisation), below :mod:`coman_drake.plotting` and the CLI.
"""
