"""Every command of README.md and docs/*.md runs as written, in order, on a fresh install.

Issue 11, item 13: the README's "Using it" block ran ``hevsim plot base.hevsim …`` with nothing
before it making ``base.hevsim``. This test reads the documents the way a new user does.

What is run, per document, in its order:

* fenced ``bash``, ``sh``, ``shell`` and ``console`` blocks, one command at a time with
  ``bash -e -o pipefail -c`` (a line ending in ``\\`` continues, a here-document runs with its
  body). In a ``console`` block only the lines starting with ``$`` are commands; the lines after
  one are its documented output: if that output starts with ``error:`` the command must fail and
  print every line shown, and every documented ``wrote …`` line must be printed as shown;
* fenced ``python`` blocks, executed in one Python process per document, so that a later block
  sees what an earlier one defined (as a reader pasting them into one session would). A fence
  whose info string carries attributes after the language, as markdown-exec's do
  (```` ```python exec="on" source="above" session="first" ````: the site build runs these,
  ``mkdocs.yml``), is a python block like any other, so this test also proves the tutorials
  run; a document's executed blocks share one markdown-exec ``session``, so that the build sees
  the one namespace this test gives them (:func:`test_executed_blocks_share_one_session`);
* a ``python`` or ``toml`` block whose first line is a comment naming a file (``# ctrl.py``,
  ``# bad.toml``) is that file's text: it is saved in the working folder, not executed (the
  document has the reader save it and build or run it). Other ``toml`` blocks are not read.

Each document runs in its own fresh temporary folder holding a copy of the checkout's
``examples/`` (the README is read from a checkout: ``pip install .``), with the package under
test importable (``PYTHONPATH`` = this tree's ``src``) and ``hevsim``, ``python`` and ``python3``
on ``PATH`` resolving to this tree and this interpreter. Only files carry over between commands,
not the shell's state (``cd``, variables), and the documents use none.

Not run as written, by these rules only (the full list is :data:`SKIPPED`, which
:func:`test_the_skip_list_is_the_documents_own` holds equal to what the rules find):

* installing (``python3 -m venv``, ``. .venv/bin/activate``, ``pip install``): the fresh-install
  CI has done it already, and this test runs against that install; the rest of such a line (after
  ``&&``) is run;
* ``pytest``: the test suite, which includes this test;
* commands documented as long (:data:`LONG`): a fast equivalent is run instead;
* python blocks with a ``...`` placeholder value (:data:`PLACEHOLDER_BLOCKS`, empty today: the
  documents' examples are all runnable).
"""

from __future__ import annotations

import ast
import json
import os
import re
import select
import shlex
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from conftest import SRC_DIR

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = (
    "README.md",
    *sorted(p.relative_to(ROOT).as_posix() for p in ROOT.glob("docs/**/*.md")),
)

SHELL_LANGUAGES = {"bash", "sh", "shell", "console"}
PYTHON_LANGUAGES = {"python", "py"}
FILE_LANGUAGES = {"toml"}  # read only as files to save (a first line ``# name.toml``)

INSTALL = (
    "installs: the fresh-install CI has installed the package already (pip install -e '.[test]')"
)
PYTEST = "runs the test suite, which includes this test"

#: the fast equivalent of ``examples/battery_isa_sweep.toml`` (56 rows of three runs each):
#: the same vehicle, parameters, derived keys, outputs and Pareto pair, 2 x 2 variants on the
#: 660-s JP 10-15 cycle without the SOC correction (4 runs, a few seconds)
FAST_SWEEP_FILE = "fast_battery_isa_sweep.toml"
FAST_SWEEP = """\
# tests/test_docs_commands.py: examples/battery_isa_sweep.toml made small
name = "battery_isa"
vehicle = "hev"
cycles = ["jp1015"]
method = "grid"
soc_correction = false
outputs = ["fuel_l_per_100km", "engine_mean_efficiency", "battery_energy_fraction_of_fuel"]
pareto = ["fuel_economy_km_per_l:max", "battery.capacity_ah:min"]

[parameters]
"isa.max_power_motoring_w" = { values = [10000.0, 15000.0] }
"battery.capacity_ah" = { values = [3.0, 6.0] }

[derived]
"isa.max_power_generating_w" = { from = "isa.max_power_motoring_w", scale = 1.1666666666666667 }
"isa.max_torque_n_m" = { from = "isa.max_power_motoring_w", scale = 0.011333333333333334 }
"isa.torque_scale" = { from = "isa.max_power_motoring_w", scale = 0.00024372759856630823 }
"""
_SWEEP_INSTEAD = (
    "long: 56 rows x 3 simulations (FTP-75 and HWFET, SOC-corrected), about 2 min on 2 cores "
    "(docs/sweeps.md); instead the whole file is checked (--check) and a 2 x 2 sweep of the same "
    "parameters on JP 10-15 is run into the same folder, for the `hevsim sweep plot` after it"
)

_SERIES_SWEEP_INSTEAD = (
    "long: 18 rows x 3 simulations of the series hybrid (FTP-75 and HWFET, SOC-corrected), "
    "minutes on 2 cores; instead the whole file is checked (--check)"
)

_OPTIMIZE_INSTEAD = (
    "long: 36 HEV designs x FTP-75 and HWFET, SOC-corrected, and a WOT each (docs/design.md "
    "gives its wall time); instead `hevsim optimize --help` (tests/test_optimize.py runs it small)"
)

#: the EPA development half shipped in the package
EPA_DEV_FILE = ROOT / "src" / "hevsim" / "data" / "epa" / "test_cars_2022_dev.csv"
_EPA_COMMAND = (
    "hevsim validate epa src/hevsim/data/epa/test_cars_2022_dev.csv --out epa_validation "
    "--workers 2"
)
_EPA_INSTEAD = (
    "long: 611 vehicles x FTP-75 and HWFET (37 min on 2 cores, docs/epa_validation.md); instead "
    "the shipped file's first 4 records are validated"
)

_CALIBRATE = (
    "hevsim calibrate cx5_at --against cx5_bags.toml "
    "--fit engine.indicated_efficiency_ref_homogeneous=0.30:0.50"
)
_CALIBRATE_STARTS = (
    f"{_CALIBRATE} --fit engine.friction_scale=0.5:1.5 --starts 4 --out cx5_at_starts.toml "
    "--no-progress"
)
_CALIBRATE_PYMOO = (
    f"{_CALIBRATE} --method pymoo --population 8 --generations 6 --out cx5_at_nsga.toml "
    "--no-progress"
)
_CALIBRATE_STARTS_INSTEAD = (
    "long: four least-squares descents on FTP-75 and HWFET (218 simulations, docs/calibration.md "
    "gives its wall time); instead two starts of two evaluations each"
)
_CALIBRATE_PYMOO_INSTEAD = (
    "long: 48 NSGA-II points on FTP-75 and HWFET (98 simulations, docs/calibration.md gives its "
    "wall time); instead one generation of 4"
)

_SITE_INSTEAD = (
    "long: the whole documentation site with every tutorial run (1.5-2.5 min on 2 cores), "
    "which .ci/run builds after the tests; its tutorials' blocks are run by this test, and "
    "tests/test_docs_site.py builds a small site with the same configuration, strict; instead "
    "`mkdocs --version` shows the documented builder is installed"
)

#: commands documented as long: command (as shlex.join of its words) -> (reason, run instead)
LONG: dict[str, tuple[str, list[str]]] = {
    "mkdocs build --strict": (_SITE_INSTEAD, ["mkdocs --version"]),
    "hevsim paper --out out/paper": (
        "long: the paper's eight full-cycle runs and 42 figures (minutes on 2 cores); "
        "instead `hevsim paper --help` shows the command and its options exist",
        ["hevsim paper --help"],
    ),
    "hevsim sweep examples/battery_isa_sweep.toml --out out/sweep": (
        _SWEEP_INSTEAD,
        [
            "hevsim sweep examples/battery_isa_sweep.toml --out out/sweep --check",
            f"hevsim sweep {FAST_SWEEP_FILE} --out out/sweep --no-progress",
        ],
    ),
    "hevsim sweep examples/battery_isa_sweep.toml --out out/battery_isa": (
        _SWEEP_INSTEAD,
        [
            "hevsim sweep examples/battery_isa_sweep.toml --out out/battery_isa --check",
            f"hevsim sweep {FAST_SWEEP_FILE} --out out/battery_isa --no-progress",
        ],
    ),
    "hevsim perf baseline hev --plot docs/img/performance_wot.png": (
        "long: 2 x 6 performance tests, bisections of 60 s climbs (1-2.5 min on 2 cores); "
        "instead the standing start of both vehicles is run and drawn",
        ["hevsim perf baseline hev --tests standing_start --plot out/wot.png"],
    ),
    "hevsim optimize examples/hev_sizing_optimize.toml --out out/hev_sizing": (
        _OPTIMIZE_INSTEAD,
        ["hevsim optimize --help"],
    ),
    "hevsim sensitivity examples/hev_sensitivity.toml --out out/hev_sensitivity": (
        "long: 16 HEV designs x FTP-75 and HWFET, SOC-corrected (docs/design.md gives its wall "
        "time); instead `hevsim sensitivity --help` (tests/test_optimize.py runs it small)",
        ["hevsim sensitivity --help"],
    ),
    "hevsim sweep examples/series_genset_sweep.toml --out out/series_genset": (
        _SERIES_SWEEP_INSTEAD,
        ["hevsim sweep examples/series_genset_sweep.toml --out out/series_genset --check"],
    ),
    _CALIBRATE_STARTS: (
        _CALIBRATE_STARTS_INSTEAD,
        [
            _CALIBRATE_STARTS.replace("--starts 4", "--starts 2 --max-evaluations 2"),
            "grep -q 'kept start' cx5_at_starts.toml",
        ],
    ),
    _CALIBRATE_PYMOO: (
        _CALIBRATE_PYMOO_INSTEAD,
        [
            _CALIBRATE_PYMOO.replace(
                "--population 8 --generations 6", "--population 4 --generations 1"
            ),
            "test -s cx5_at_nsga_pareto.csv && test -s cx5_at_nsga_pareto.png",
        ],
    ),
    _EPA_COMMAND: (
        _EPA_INSTEAD,
        [f"hevsim validate epa {EPA_DEV_FILE} --limit 4 --out out/epa --workers 1 --no-progress"],
    ),
}

#: the README's "Two commands", also on the site's front page (docs/index.md)
_TWO_COMMANDS = {
    "python3 -m venv .venv": INSTALL,
    ". .venv/bin/activate": INSTALL,
    "pip install .": INSTALL,
    "pip install -e '.[test]'": INSTALL,
    "pytest": PYTEST,
    "hevsim paper --out out/paper": LONG["hevsim paper --out out/paper"][0],
}

#: every command of the documents not run as written, with its reason ("document" means where)
SKIPPED: dict[tuple[str, str], str] = {
    **{(d, c): r for d in ("README.md", "docs/index.md") for c, r in _TWO_COMMANDS.items()},
    ("docs/epa_validation.md", _EPA_COMMAND): _EPA_INSTEAD,
    ("docs/calibration.md", _CALIBRATE_STARTS): _CALIBRATE_STARTS_INSTEAD,
    ("docs/calibration.md", _CALIBRATE_PYMOO): _CALIBRATE_PYMOO_INSTEAD,
    ("README.md", "pip install -e '.[docs]'"): INSTALL,
    ("README.md", "mkdocs build --strict"): _SITE_INSTEAD,
    ("README.md", "hevsim sweep examples/battery_isa_sweep.toml --out out/sweep"): _SWEEP_INSTEAD,
    ("docs/sweeps.md", "hevsim sweep examples/battery_isa_sweep.toml --out out/battery_isa"): (
        _SWEEP_INSTEAD
    ),
    ("README.md", "hevsim optimize examples/hev_sizing_optimize.toml --out out/hev_sizing"): (
        _OPTIMIZE_INSTEAD
    ),
    ("docs/design.md", "pip install 'hevsim[design]'"): INSTALL,
    ("docs/design.md", "hevsim optimize examples/hev_sizing_optimize.toml --out out/hev_sizing"): (
        _OPTIMIZE_INSTEAD
    ),
    (
        "docs/design.md",
        "hevsim sensitivity examples/hev_sensitivity.toml --out out/hev_sensitivity",
    ): LONG["hevsim sensitivity examples/hev_sensitivity.toml --out out/hev_sensitivity"][0],
    (
        "docs/architectures/series.md",
        "hevsim sweep examples/series_genset_sweep.toml --out out/series_genset",
    ): _SERIES_SWEEP_INSTEAD,
    ("docs/performance.md", "hevsim perf baseline hev --plot docs/img/performance_wot.png"): LONG[
        "hevsim perf baseline hev --plot docs/img/performance_wot.png"
    ][0],
}

#: python blocks that are illustrations with ``...`` placeholders: (document, line) -> reason
PLACEHOLDER_BLOCKS: dict[tuple[str, int], str] = {}

#: a command or python block that takes longer than this [s] fails the test
TIMEOUT_S = 300.0


# ---------------------------------------------------------------------------------------------
# reading the documents


@dataclass
class Block:
    """One fenced code block: its language, the line of its first content line, its lines."""

    document: str
    language: str
    line: int
    lines: list[str]
    attributes: dict[str, str] = field(default_factory=dict)  # after the language: exec="on"

    @property
    def executed_at_build(self) -> bool:
        """Whether markdown-exec runs this block when the site is built."""
        return self.attributes.get("exec", "").lower() in {"on", "1", "true", "yes"}

    @property
    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


@dataclass
class Command:
    """One shell command of a block, with the output the document shows for it (console)."""

    line: int
    text: str
    output: list[str] = field(default_factory=list)


def read_blocks(document: str) -> list[Block]:
    """The fenced code blocks of ``document`` in order (shell, python and toml only)."""
    blocks: list[Block] = []
    current: Block | None = None
    fence = re.compile(r"^\s*```\s*([\w+-]*)(.*)$")
    for number, raw in enumerate((ROOT / document).read_text(encoding="utf-8").splitlines(), 1):
        if current is None:
            m = fence.match(raw)
            if m:
                current = Block(
                    document, m.group(1).lower(), number + 1, [], fence_attributes(m.group(2))
                )
        elif raw.strip().startswith("```"):
            if current.language in SHELL_LANGUAGES | PYTHON_LANGUAGES | FILE_LANGUAGES:
                blocks.append(current)
            current = None
        else:
            current.lines.append(raw)
    assert current is None, (
        f"{document}: a code block opened at line {current.line - 1} is not closed"
    )
    return blocks


def fence_attributes(info: str) -> dict[str, str]:
    """The ``key="value"`` attributes of a fence's info string after its language."""
    return {k: v for k, v in re.findall(r'([\w-]+)="([^"]*)"', info)}


def shell_commands(block: Block) -> list[Command]:
    """The commands of a shell block: continuations joined, here-documents kept with their body."""
    commands: list[Command] = []
    console = block.language == "console"
    lines = list(enumerate(block.lines, block.line))
    i = 0
    while i < len(lines):
        number, raw = lines[i]
        i += 1
        if console:
            if not raw.startswith("$"):
                if commands and raw.strip():
                    commands[-1].output.append(raw.strip())
                continue
            raw = raw[1:].lstrip()
        if not raw.strip() or raw.lstrip().startswith("#"):
            continue
        text = raw
        while text.endswith("\\") and i < len(lines):
            text = text[:-1] + " " + lines[i][1].lstrip().removeprefix("$ ")
            i += 1
        heredoc = re.search(r"<<-?\s*['\"]?(\w+)['\"]?", text)
        if heredoc:
            while i < len(lines):
                body = lines[i][1]
                i += 1
                text += "\n" + body
                if body.strip() == heredoc.group(1):
                    break
        commands.append(Command(number, text))
    return commands


def words(part: str) -> list[str]:
    """The words of one command, comments dropped (for classifying it, never for running it)."""
    return shlex.split(part.split("\n", 1)[0], comments=True)


def skip_reason(document: str, w: list[str]) -> str | None:
    """Why the command of words ``w`` is not run as written, or None to run it."""
    key = shlex.join(w)
    is_python = bool(w) and re.fullmatch(r"python3?(\.\d+)?", w[0]) is not None
    if w[:2] in (["pip", "install"], ["pip3", "install"]) or (
        is_python and w[1:4] == ["-m", "pip", "install"]
    ):
        return INSTALL
    if (is_python and w[1:3] == ["-m", "venv"]) or (
        len(w) == 2 and w[0] in (".", "source") and w[1].endswith("bin/activate")
    ):
        return INSTALL
    if w[:1] in (["pytest"], ["py.test"]) or (is_python and w[1:3] == ["-m", "pytest"]):
        return PYTEST
    if key in LONG:
        return LONG[key][0]
    return None


@dataclass
class Step:
    """What to run for one command: the shell text, or nothing, and what was left out."""

    command: Command
    run: list[str]
    skipped: list[tuple[str, str]]  # (command as words, reason)
    replaced: bool


def plan(document: str, command: Command) -> Step:
    """Split a command at ``&&``; leave out the parts the rules skip, replace the long ones."""
    if "\n" in command.text:  # a here-document: run as it is
        return Step(command, [command.text], [], False)
    run: list[str] = []
    skipped: list[tuple[str, str]] = []
    replaced = False
    for part in re.split(r"\s&&\s", command.text):
        w = words(part)
        reason = skip_reason(document, w)
        if reason is None:
            run.append(part.strip())
            continue
        key = shlex.join(w)
        skipped.append((key, reason))
        if key in LONG:
            run.extend(LONG[key][1])
            replaced = True
    return Step(command, run, skipped, replaced)


def placeholder(block: Block) -> bool:
    """Whether a python block uses ``...`` as a value (an illustration, not a program)."""
    tree = ast.parse(block.text)
    return any(isinstance(n, ast.Constant) and n.value is Ellipsis for n in ast.walk(tree))


def saved_file(block: Block) -> str | None:
    """The file a python or toml block is the text of (first line ``# name.py``), or None."""
    first = block.lines[0].strip() if block.lines else ""
    m = re.fullmatch(r"#\s*([\w-][\w.-]*\.(?:py|toml))(?:[\s:].*)?", first)
    return m.group(1) if m else None


# ---------------------------------------------------------------------------------------------
# running them


#: the Python session of one document: reads blocks as JSON lines, executes them in one namespace
#: and answers on the file descriptor given as its argument
SESSION = r"""
import json, os, sys, traceback
answers = os.fdopen(int(sys.argv[1]), "w")
namespace = {"__name__": "__main__"}
for line in sys.stdin:
    block = json.loads(line)
    code = "\n" * (block["line"] - 1) + block["code"]
    try:
        exec(compile(code, block["document"], "exec"), namespace)
        answer = {"ok": True}
    except BaseException:
        answer = {"ok": False, "traceback": traceback.format_exc()}
    sys.stdout.flush()
    sys.stderr.flush()
    answers.write(json.dumps(answer) + "\n")
    answers.flush()
"""


def _tail(text: str, n: int = 25) -> str:
    return "\n".join(text.strip().splitlines()[-n:])


class PythonSession:
    """One Python process per document, so its python blocks share their names."""

    def __init__(self, cwd: Path, env: dict[str, str], log: Path) -> None:
        self.log = log
        read_fd, write_fd = os.pipe()
        self.log_file = log.open("w")
        self.process = subprocess.Popen(
            [sys.executable, "-c", SESSION, str(write_fd)],
            cwd=cwd,
            env=env,
            stdin=subprocess.PIPE,
            stdout=self.log_file,
            stderr=subprocess.STDOUT,
            pass_fds=(write_fd,),
            text=True,
        )
        os.close(write_fd)
        self.answers = os.fdopen(read_fd)

    def run(self, block: Block) -> None:
        start = self.log.stat().st_size
        message = {"document": block.document, "line": block.line, "code": block.text}
        self.process.stdin.write(json.dumps(message) + "\n")
        self.process.stdin.flush()
        ready, _, _ = select.select([self.answers], [], [], TIMEOUT_S)
        line = self.answers.readline() if ready else ""
        output = self.log.read_text(encoding="utf-8", errors="replace")[start:]
        where = f"{block.document}:{block.line}: python block"
        if not ready:
            pytest.fail(f"{where} took more than {TIMEOUT_S:.0f} s\n{_tail(output)}", pytrace=False)
        if not line:
            pytest.fail(
                f"{where}: the Python process ended ({self.process.poll()})\n{_tail(output)}",
                pytrace=False,
            )
        answer = json.loads(line)
        if not answer["ok"]:
            pytest.fail(
                f"{where} failed:\n{_tail(output, 10)}\n{_tail(answer['traceback'])}", pytrace=False
            )

    def close(self) -> None:
        self.process.stdin.close()
        try:
            self.process.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.answers.close()
        self.log_file.close()


def fresh_folder(tmp: Path) -> tuple[Path, dict[str, str]]:
    """A working folder like a fresh checkout's, and the environment of a fresh install."""
    work = tmp / "work"
    shutil.copytree(ROOT / "examples", work / "examples")
    bin_dir = tmp / "bin"
    bin_dir.mkdir()
    shims = {
        "hevsim": f'exec "{sys.executable}" -m hevsim "$@"\n',
        "python": f'exec "{sys.executable}" "$@"\n',
        "python3": f'exec "{sys.executable}" "$@"\n',
    }
    for name, body in shims.items():
        shim = bin_dir / name
        shim.write_text("#!/bin/sh\n" + body)
        shim.chmod(0o755)
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC_DIR)
    # the interpreter's own folder next, for its console scripts (pythonfmu)
    env["PATH"] = os.pathsep.join([str(bin_dir), str(Path(sys.executable).parent), env["PATH"]])
    env["MPLBACKEND"] = "Agg"
    env.pop("PYTHONSTARTUP", None)
    return work, env


def run_command(document: str, step: Step, cwd: Path, env: dict[str, str]) -> None:
    """Run the step's shell commands; fail naming the document, line, command and stderr."""
    command = step.command
    expect_error = bool(command.output) and command.output[0].startswith("error:")
    printed = ""
    for text in step.run:
        res = subprocess.run(
            ["bash", "-e", "-o", "pipefail", "-c", text],
            cwd=cwd,
            env=env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT_S,
        )
        printed += res.stdout + res.stderr
        where = f"{document}:{command.line}: `{text}`"
        if expect_error:
            assert res.returncode != 0, f"{where} should fail as documented, but exited 0"
        elif res.returncode != 0:
            pytest.fail(
                f"{where} exited {res.returncode}\n--- stderr (tail)\n{_tail(res.stderr)}"
                f"\n--- stdout (tail)\n{_tail(res.stdout, 10)}",
                pytrace=False,
            )
    if step.replaced:
        return  # the output shown is the long command's, not its fast equivalent's
    flat = " ".join(printed.split())
    for shown in command.output:
        if expect_error or shown.startswith("wrote "):
            assert " ".join(shown.split()) in flat, (
                f"{document}:{command.line}: `{command.text}` does not print, as documented:\n"
                f"{shown}\n--- it printed (tail)\n{_tail(printed)}"
            )


def found_skips() -> dict[tuple[str, str], str]:
    """What the rules leave out of every document: (document, command) -> reason."""
    skips: dict[tuple[str, str], str] = {}
    for document in DOCUMENTS:
        for block in read_blocks(document):
            if block.language in SHELL_LANGUAGES:
                for command in shell_commands(block):
                    for key, reason in plan(document, command).skipped:
                        skips[(document, key)] = reason
    return skips


def test_the_skip_list_is_the_documents_own():
    """SKIPPED lists exactly what the rules leave out, so no command is skipped unseen."""
    assert found_skips() == SKIPPED
    placeholders = {
        (b.document, b.line)
        for d in DOCUMENTS
        for b in read_blocks(d)
        if b.language in PYTHON_LANGUAGES and placeholder(b)
    }
    assert placeholders == set(PLACEHOLDER_BLOCKS), (
        "python blocks with a `...` placeholder: make them runnable, or list them in "
        "PLACEHOLDER_BLOCKS with the reason"
    )


def test_executed_blocks_share_one_session():
    """A document's markdown-exec blocks are python, in one session, and none is a saved file.

    The site build (markdown-exec) gives each ``session`` its own namespace and a block without
    one a fresh namespace; this test runs a document's python blocks in one namespace. The two
    agree only if a document's executed blocks all name the same session; a block this test
    saves as a file (first line ``# name.py``) would be executed by the build instead.
    """
    for document in DOCUMENTS:
        executed = [b for b in read_blocks(document) if b.executed_at_build]
        where = [f"{document}:{b.line}" for b in executed]
        assert all(b.language in PYTHON_LANGUAGES for b in executed), where
        sessions = {b.attributes.get("session") for b in executed}
        assert len(sessions) <= 1 and None not in sessions, (
            f"{document}: executed blocks in sessions {sessions}: give them all one session"
        )
        assert not [b for b in executed if saved_file(b)], where


def test_the_reader_rules():
    """Continuations, here-documents, console prompts and `&&` parts are read as bash would."""
    block = Block(
        "x.md",
        "console",
        10,
        ["$ hevsim run \\", "    --out a.csv", "wrote a.csv", "$ cat > f <<'EOF'", "a", "EOF"],
    )
    first, second = shell_commands(block)
    fence = 'python exec="on" source="above" session="first" result="text"'
    assert fence_attributes(fence.removeprefix("python")) == {
        "exec": "on",
        "source": "above",
        "session": "first",
        "result": "text",
    }
    assert (first.line, first.text, first.output) == (
        10,
        "hevsim run  --out a.csv",
        ["wrote a.csv"],
    )
    assert (second.line, second.text) == (13, "cat > f <<'EOF'\na\nEOF")
    step = plan("x.md", Command(1, "python3 -m venv .venv && . .venv/bin/activate && pytest -x"))
    assert step.run == [] and [r for _, r in step.skipped] == [INSTALL, INSTALL, PYTEST]
    step = plan("x.md", Command(1, "pip install . && hevsim paper --out out/paper  # note"))
    assert step.run == ["hevsim paper --help"] and step.replaced


@pytest.mark.slow
@pytest.mark.parametrize("document", DOCUMENTS)
def test_document_commands_run_as_written_in_order(document, tmp_path, capsys):
    """Every shell command and python block of the document runs, in order, in a fresh folder."""
    work, env = fresh_folder(tmp_path)
    (work / FAST_SWEEP_FILE).write_text(FAST_SWEEP)
    which = subprocess.run(
        ["bash", "-c", "command -v hevsim"], env=env, capture_output=True, text=True
    )
    assert which.stdout.strip() == str(tmp_path / "bin" / "hevsim")

    session: PythonSession | None = None
    left_out: list[str] = []
    start = time.perf_counter()
    try:
        for block in read_blocks(document):
            if block.language in SHELL_LANGUAGES:
                for command in shell_commands(block):
                    step = plan(document, command)
                    left_out += [f"{document}:{command.line}: {k} ({r})" for k, r in step.skipped]
                    run_command(document, step, work, env)
            elif (name := saved_file(block)) is not None:
                (work / name).write_text(block.text, encoding="utf-8")
            elif block.language in FILE_LANGUAGES:
                continue  # a file shown, not one the reader is told to save
            elif (document, block.line) in PLACEHOLDER_BLOCKS:
                left_out.append(f"{document}:{block.line}: python block (placeholders)")
            else:
                if session is None:
                    session = PythonSession(work, env, tmp_path / "python.log")
                session.run(block)
    finally:
        if session is not None:
            session.close()
    with capsys.disabled():
        print(f"\n{document}: ran in {time.perf_counter() - start:.1f} s; not run as written:")
        for line in left_out:
            print(f"  {line}")
