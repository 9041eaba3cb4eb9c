"""The documentation site's build is strict: a failing example or a broken link fails it.

``mkdocs build --strict`` (the documented build, ``.ci/run``) builds the whole site with every
tutorial; here a two-page site built with the project's own ``mkdocs.yml`` (its theme, plugins
and validation settings, ``docs_dir`` replaced) shows that markdown-exec's warning for a block
that raises, and mkdocs's for a link to a missing page, each abort it, and that the same site
without them builds (a few seconds: no hevsim code runs).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytest.importorskip("mkdocs", reason="the docs extra: pip install -e '.[docs]'")
pytest.importorskip("markdown_exec", reason="the docs extra: pip install -e '.[docs]'")

GOOD = '# Good\n\n```python exec="on" source="above" session="g" result="text"\nprint(6 * 7)\n```\n'


def build(
    tmp_path: Path, pages: dict[str, str], env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "javascripts").mkdir()
    (docs / "javascripts" / "mathjax.js").write_text("")
    for name, text in pages.items():
        (docs / name).write_text(text, encoding="utf-8")
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    assert "\ndocs_dir: docs\n" in config
    config = config.replace("\ndocs_dir: docs\n", f"\ndocs_dir: {docs}\n")
    config = config.replace("\nsite_dir: site\n", f"\nsite_dir: {tmp_path / 'site'}\n")
    (tmp_path / "mkdocs.yml").write_text(config, encoding="utf-8")
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(tmp_path / "mkdocs.yml")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"} if env is None else env,
    )


def test_a_site_without_faults_builds_and_shows_the_output(tmp_path):
    res = build(tmp_path, {"index.md": GOOD})
    assert res.returncode == 0, res.stderr
    page = (tmp_path / "site" / "index.html").read_text(encoding="utf-8")
    assert "42" in page and "print" in page  # the code and its output


def test_a_failing_example_fails_the_build(tmp_path):
    bad = '# Bad\n\n```python exec="on"\nraise ValueError("deliberate failure")\n```\n'
    res = build(tmp_path, {"index.md": GOOD, "bad.md": bad})
    assert res.returncode != 0
    assert "deliberate failure" in res.stderr
    assert "Aborted with 1 warnings in strict mode" in res.stdout + res.stderr


def test_a_broken_link_fails_the_build(tmp_path):
    res = build(tmp_path, {"index.md": GOOD + "\n[gone](missing.md)\n"})
    assert res.returncode != 0
    assert "missing.md" in res.stderr


def test_a_clean_build_prints_no_warning(tmp_path):
    """Only INFO lines, with the environment as a user's (no switch that silences the theme):
    the pinned theme prints no notice of its own (pyproject.toml, the docs extra)."""
    res = build(tmp_path, {"index.md": GOOD}, env={"PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr
    lines = [line for line in (res.stdout + res.stderr).splitlines() if line.strip()]
    assert lines and all(line.startswith("INFO") for line in lines), lines


def test_every_test_the_pages_name_exists():
    """The model pages and guides list the tests that hold their figures (by hand): each named
    test file exists, and each named test function is defined in the suite."""
    import re

    texts = {p: p.read_text(encoding="utf-8") for p in (ROOT / "docs").rglob("*.md")}
    texts[ROOT / "README.md"] = (ROOT / "README.md").read_text(encoding="utf-8")
    suite = {p.name: p.read_text(encoding="utf-8") for p in (ROOT / "tests").glob("test_*.py")}
    defined = set(re.findall(r"^\s*def (test_\w+)", "\n".join(suite.values()), re.M))
    missing = []
    for page, text in texts.items():
        where = page.relative_to(ROOT)
        for name in set(re.findall(r"tests/(test_\w+\.py)", text)):
            if name not in suite:
                missing.append(f"{where}: tests/{name}")
        for name in set(re.findall(r"`(test_\w+)`|\.py::(test_\w+)", text)):
            name = next(n for n in name if n)
            if name not in defined:
                missing.append(f"{where}: {name}")
    assert not missing, missing
    assert len(defined) > 500  # the suite was read
