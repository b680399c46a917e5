"""Model files of coman_drake (installed as the coman_drake.urdf package data)."""
