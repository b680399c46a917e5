"""Tests of coman_drake.extensions, one file per extension module (a package: its test file
names may repeat those of other test folders, e.g. test_torso_feedback.py in tests/analysis/).
"""
