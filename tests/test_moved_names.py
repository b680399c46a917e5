"""The public names that moved when our extensions left the paper's blocks still import by their
old paths, are the same objects as at their new ones, and warn naming the new place.
"""

import importlib
import sys

import pytest

import coman_drake


@pytest.mark.parametrize("old, new", sorted(coman_drake.MOVED_MODULES.items()))
def test_a_moved_module_imports_by_its_old_path_and_warns(old, new):
    """``import <old>`` gives the new module's names (the same objects) with a DeprecationWarning
    naming the new path.
    """
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=f"{old} moved to {new}"):
        module = importlib.import_module(old)
    current = importlib.import_module(new)
    public = [n for n in vars(current) if not n.startswith("_")]
    assert public and all(getattr(module, n) is getattr(current, n) for n in public)


@pytest.mark.parametrize("old, name, new", [(old, name, new)
                                            for old, moved in coman_drake.MOVED_NAMES.items()
                                            for name, new in moved.items()])
def test_a_moved_name_imports_from_its_old_module_and_warns(old, name, new):
    """``from <old> import <name>`` gives the object at its new module, with a warning."""
    with pytest.warns(DeprecationWarning, match=f"{old}.{name} moved to {new}.{name}"):
        value = getattr(importlib.import_module(old), name)
    assert value is getattr(importlib.import_module(new), name)


def test_an_unknown_name_is_still_an_import_error():
    """The old modules' fallback answers only for the names that moved."""
    with pytest.raises(ImportError, match="cannot import name 'NoSuchName'"):
        from coman_drake.stabilizer.filters import NoSuchName  # noqa: F401
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("coman_drake.stabilizer.no_such_module")
