"""The documentation: the site builds with ``mkdocs build --strict`` (a broken link, a missing
snippet or a bad docstring fails), every public block has an API page, the README is a short
front door, and no issue number or ticket name appears in the product.
"""

import re
import subprocess
import sys
from pathlib import Path

import pytest

import coman_drake
from coman_drake.cli import main

ROOT = Path(__file__).resolve().parents[1]
#: An issue number in prose: "issue 16", "Issue #5", "issues 14".
ISSUE = re.compile(r"issues? ?#?[0-9]+", re.IGNORECASE)


def test_the_site_builds_strictly(tmp_path):
    """``mkdocs build --strict`` succeeds: no broken link, no missing page or snippet, no
    docstring mkdocstrings cannot read.
    """
    pytest.importorskip("mkdocs")
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d",
                             str(tmp_path / "site")], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert (tmp_path / "site" / "index.html").is_file()


def test_every_public_block_has_an_api_page():
    """Each block the package exports (every LeafSystem class of ``coman_drake``) is documented
    by an API page's ``:::`` directive, its own module or its package.
    """
    pages = "\n".join(p.read_text() for p in (ROOT / "docs" / "api").glob("*.md"))
    documented = set(re.findall(r"^::: ([\w.]+)", pages, re.MULTILINE))
    blocks = ["TerrainEstimator", "AdmittanceController", "AttitudeCompensation",
              "ComInverseKinematics", "SeriesElasticActuators", "ComanSensors",
              "PlatformMotionSource", "PushDisturbance"]
    for name in blocks:
        module = getattr(coman_drake, name).__module__
        assert module in documented, f"{name} ({module}) has no API page"
    from coman_drake import extensions
    for name in extensions.EXTENSIONS.values():
        assert name.__module__ in documented, f"extension {name.NAME} has no API page"


def test_the_readme_is_a_front_door():
    """README.md is at most 200 lines and its first set-up command comes within the first 40."""
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 200, len(lines)
    first = next(i for i, line in enumerate(lines) if "pip install" in line)
    assert first < 40, first
    assert any("pip install \".[test]\" && python -m pytest" in line for line in lines)


def _HelpTexts(capsys) -> str:
    texts = []
    for argv in [[]] + [[c, "--help"] for c in ("sysid", "stand", "run", "linearize", "sweep",
                                                "envelope", "walking", "faults")]:
        with pytest.raises(SystemExit) if argv else _NoRaise():
            main(argv)
        texts.append(capsys.readouterr().out)
    return "\n".join(texts)


class _NoRaise:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_no_issue_numbers_in_the_product(capsys):
    """No issue number in the package, the docs, the notebooks, the benchmarks, the README,
    mkdocs.yml, the changelog or the CLI's help texts; the check finds one where there is one.
    """
    assert ISSUE.search("as issue 16 asks") and ISSUE.search("Issue #3")
    assert not ISSUE.search("the issue of latency")
    files = [p for d in ("coman_drake", "docs", "notebooks", "benchmarks")
             for p in (ROOT / d).rglob("*") if p.suffix in (".py", ".md", ".yaml", ".yml", ".ipynb")]
    files += [ROOT / "README.md", ROOT / "mkdocs.yml", ROOT / "CHANGELOG.md"]
    found = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in files
             for m in ISSUE.finditer(p.read_text())]
    assert not found, found
    help_text = _HelpTexts(capsys)
    assert "run" in help_text and not ISSUE.search(help_text)
