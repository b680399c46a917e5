"""The suite's collection order (tests/conftest.py): the files it names first exist, and they
are collected before every other file.
"""

from pathlib import Path

from conftest import LONGEST_FIRST, pytest_collection_modifyitems

ROOT = Path(__file__).resolve().parents[1]


def test_the_longest_files_named_first_exist():
    assert [p for p in LONGEST_FIRST if not (ROOT / p).is_file()] == []


def test_the_longest_files_are_collected_first_in_their_order_and_the_rest_keep_theirs():
    class Item:
        def __init__(self, nodeid):
            self.nodeid = nodeid

    others = ["tests/test_a.py::t1", "tests/robot/test_b.py::t2", "tests/test_a.py::t3"]
    named = [f"{p}::t" for p in reversed(LONGEST_FIRST)]
    items = [Item(n) for n in [others[0], *named[:2], others[1], *named[2:], others[2]]]
    pytest_collection_modifyitems(None, items)
    assert [i.nodeid for i in items] == [f"{p}::t" for p in LONGEST_FIRST] + others
