"""Where a warm run's time goes, by compiled function, source file and source line (Linux perf).

Run from the repository root (needs ``perf``, ``readelf`` and ``objdump`` on the PATH)::

    PYTHONPATH=src python benchmarks/profile_kernel.py [--vehicle hev] [--cycle ftp75]
        [--seconds 30] [--top 60] [--keep DIR]

numba's JIT code has no symbols perf can read, and its inlining (``inline_kernel``, the
templates' ``inline=True``) folds most of a run into one function, so a profile by function
says little. This script:

1. copies ``src/hevsim`` into a scratch folder and compiles it there with line tables
   (``debug=True`` without numba's extended variable lifetimes and bounds checks, which
   ``NUMBA_DEBUGINFO`` would also turn on and which slow the code by about 70 %);
2. pads every kernel module with a distinct multiple of 10 000 blank lines at its top: numba
   writes an inlined function's lines under its caller's file, so the line number is what says
   which file a line came from;
3. runs the vehicle on the cycle once (compiling: numba keeps the object code of what it
   compiled in this process), writes each compiled library's object code and load address,
   then repeats the run for ``--seconds`` under ``perf record``;
4. maps every sample's address into its library's object code and, through ``objdump -l``,
   onto a source line.

The build with line tables runs about 15 % slower than the shipped one (printed, beside the
shipped build's time from ``bench_simulate.py``); the shares, not the seconds, are the result.
A benchmark, never a timed test (STYLE.md).
"""

from __future__ import annotations

import argparse
import bisect
import collections
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
SOURCE = HERE / "src" / "hevsim"
KERNEL_FOLDERS = ("core", "components", "controllers", "architectures")
PAD_LINES = 10_000

#: the shared numba options, and what the profiling build puts after them
JIT_ANCHOR = '    "_nrt": False,\n}'
JIT_WITH_LINES = (
    '    "_nrt": False,\n'
    '    "debug": True,\n'
    '    "_dbg_extend_lifetimes": False,\n'
    '    "boundscheck": False,\n'
    "}"
)

_WORKER = r"""
import gc, json, os, sys, time, warnings
warnings.simplefilter("ignore")
import hevsim
from numba.core.registry import CPUDispatcher
vehicle, cycle, seconds, out = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
config = hevsim.SimulationConfig(on_trace_miss="ignore", soc_correction="none")
hevsim.simulate(vehicle, cycle, config)  # compiles here: the object code stays in memory
libraries = []
for obj in gc.get_objects():
    if not isinstance(obj, CPUDispatcher):
        continue
    for cres in obj.overloads.values():
        try:
            blob = cres.library._get_compiled_object()
            address = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
        except Exception:  # loaded from a cache, or not a function of its own
            continue
        path = os.path.join(out, f"lib{len(libraries)}.o")
        with open(path, "wb") as f:
            f.write(blob)
        libraries.append({"path": path, "symbol": cres.fndesc.llvm_func_name, "address": address})
with open(os.path.join(out, "libraries.json"), "w") as f:
    json.dump(libraries, f)
t0, runs = time.perf_counter(), 0
while time.perf_counter() - t0 < seconds:
    hevsim.simulate(vehicle, cycle, config)
    runs += 1
print(json.dumps({"runs": runs, "run_s": (time.perf_counter() - t0) / runs}), flush=True)
"""


def build_profiling_tree(scratch: Path) -> dict[int, str]:
    """Copy the package into ``scratch/src`` with line tables on and its kernel modules padded;
    returns padding index -> module path (``core/loop.py``)."""
    target = scratch / "src" / "hevsim"
    shutil.copytree(SOURCE, target, ignore=shutil.ignore_patterns("__pycache__", "_kernels"))
    jit = target / "core" / "jit.py"
    text = jit.read_text()
    if JIT_ANCHOR not in text:
        sys.exit(f"{jit.relative_to(scratch)}: JIT_OPTIONS no longer ends with {JIT_ANCHOR!r}")
    jit.write_text(text.replace(JIT_ANCHOR, JIT_WITH_LINES, 1))
    modules = {}
    for folder in KERNEL_FOLDERS:
        for path in sorted((target / folder).glob("*.py")):
            index = len(modules) + 1
            modules[index] = f"{folder}/{path.name}"
            path.write_text("\n" * (index * PAD_LINES) + path.read_text())
    return modules


def functions_of(library: dict) -> list[tuple[int, int, str, str, int]]:
    """(start, end, symbol, object path, load base) of every function in one library."""
    table = subprocess.run(
        ["readelf", "-sW", library["path"]], capture_output=True, text=True, check=True
    ).stdout
    symbols = []
    for line in table.splitlines():
        fields = line.split()
        if len(fields) >= 8 and fields[3] == "FUNC" and fields[6] != "UND":
            symbols.append((int(fields[1], 16), int(fields[2]), fields[7]))
    offsets = {name: value for value, _, name in symbols}
    if library["symbol"] not in offsets:
        return []
    base = library["address"] - offsets[library["symbol"]]
    return [(base + v, base + v + size, name, library["path"], base) for v, size, name in symbols]


def line_table(path: str, modules: dict[int, str]) -> tuple[list[int], list[str]]:
    """Instruction offsets of an object file and the source line (``module:line``) of each."""
    listing = subprocess.run(
        ["objdump", "-d", "-l", "--no-show-raw-insn", path], capture_output=True, text=True
    ).stdout
    current = "?"
    offsets, lines = [], []
    for line in listing.splitlines():
        match = re.match(r"^(/\S+\.py):(\d+)", line)
        if match:
            number = int(match.group(2))
            module = modules.get(number // PAD_LINES)
            current = f"{module}:{number % PAD_LINES}" if module else f"?:{number}"
            continue
        match = re.match(r"^\s+([0-9a-f]+):", line)
        if match:
            offsets.append(int(match.group(1), 16))
            lines.append(current)
    return offsets, lines


def source_text(location: str) -> str:
    module, _, number = location.rpartition(":")
    try:
        return (SOURCE / module).read_text().splitlines()[int(number) - 1].strip()
    except (OSError, ValueError, IndexError):
        return ""


def short_name(symbol: str) -> str:
    """``module.function`` from numba's mangled name (``_ZN6hevsim4core4loop...``)."""
    words, i = [], symbol.find("_ZN") + 3 if "_ZN" in symbol else 0
    while i < len(symbol) and symbol[i].isdigit():
        j = i
        while j < len(symbol) and symbol[j].isdigit():
            j += 1
        length = int(symbol[i:j])
        words.append(symbol[j : j + length])
        i = j + length
    return ".".join(words[-2:]) if words else symbol[:60]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", default="hev")
    parser.add_argument("--cycle", default="ftp75")
    parser.add_argument("--seconds", type=float, default=30.0, help="warm runs under perf")
    parser.add_argument("--frequency", type=int, default=2000, help="perf samples per second")
    parser.add_argument("--top", type=int, default=60, help="source lines to print")
    parser.add_argument("--keep", type=Path, help="keep the scratch folder here")
    args = parser.parse_args()
    for tool in ("perf", "readelf", "objdump"):
        if shutil.which(tool) is None:
            sys.exit(f"profile_kernel.py needs {tool!r} on the PATH")
    try:
        if args.keep is None:
            scratch = Path(tempfile.mkdtemp(prefix="hevsim-profile-"))
        else:
            scratch = args.keep
            if scratch.exists() and any(scratch.iterdir()):
                sys.exit(f"--keep {scratch}: the folder is not empty (give a new or empty one)")
            scratch.mkdir(parents=True, exist_ok=True)
        modules = build_profiling_tree(scratch)
    except OSError as error:
        sys.exit(f"profile_kernel.py: cannot write the scratch folder: {error}")
    out = scratch / "libraries"
    out.mkdir(exist_ok=True)
    env = {**os.environ, "PYTHONPATH": str(scratch / "src"), "NUMBA_NUM_THREADS": "1"}
    env["HEVSIM_KERNEL_CACHE"] = str(scratch / "cache")  # compiled here, never a cache hit
    print(f"compiling {args.vehicle} with line tables in {scratch} (a few minutes) ...", flush=True)
    data = scratch / "perf.data"
    record = subprocess.run(
        ["perf", "record", "-q", "-F", str(args.frequency), "-o", str(data), sys.executable,
         "-c", _WORKER, args.vehicle, args.cycle, str(args.seconds), str(out)],
        env=env, capture_output=True, text=True,
    )  # fmt: skip
    if record.returncode != 0:
        sys.exit(f"perf record failed:\n{record.stderr[-2000:]}")
    timing = json.loads(record.stdout.strip().splitlines()[-1])
    ips = subprocess.run(
        ["perf", "script", "-i", str(data), "-F", "ip"], capture_output=True, text=True
    ).stdout.split()
    intervals = []
    for library in json.loads((out / "libraries.json").read_text()):
        intervals.extend(functions_of(library))
    intervals.sort()
    starts = [interval[0] for interval in intervals]
    by_function = collections.Counter()
    offsets_by_object = collections.defaultdict(collections.Counter)
    for text in ips:
        ip = int(text, 16)
        j = bisect.bisect_right(starts, ip) - 1
        if j >= 0 and ip < intervals[j][1]:
            start, _, symbol, path, base = intervals[j]
            by_function[symbol] += 1
            offsets_by_object[path][ip - base] += 1
    compiled = sum(by_function.values())
    if compiled == 0:
        sys.exit("no sample fell in compiled code: is perf allowed to sample this process?")
    by_line = collections.Counter()
    for path, counts in offsets_by_object.items():
        offsets, lines = line_table(path, modules)
        for offset, n in counts.items():
            j = bisect.bisect_right(offsets, offset) - 1
            by_line[lines[j] if j >= 0 else "?"] += n
    by_module = collections.Counter()
    for location, n in by_line.items():
        by_module[location.rpartition(":")[0]] += n

    print(f"\n{args.vehicle} on {args.cycle}: {timing['runs']} warm runs, "
          f"{timing['run_s']:.3f} s each with line tables; {compiled} samples in compiled code "
          f"of {len(ips)} in all (the rest is the compile and Python)")  # fmt: skip
    print("\nby compiled function (inlined code counts in its caller)")
    for symbol, n in by_function.most_common(15):
        print(f"{100 * n / compiled:6.2f} %  {short_name(symbol)}")
    print("\nby source file")
    for module, n in by_module.most_common():
        print(f"{100 * n / compiled:6.2f} %  {module}")
    print(f"\nby source line (top {args.top})")
    for location, n in by_line.most_common(args.top):
        print(f"{100 * n / compiled:6.2f} %  {location:38s} {source_text(location)[:80]}")
    if args.keep is None:
        shutil.rmtree(scratch, ignore_errors=True)
    else:
        print(f"\nkept in {scratch}: src/ (the padded copy), perf.data, libraries/ (object code)")


if __name__ == "__main__":
    main()
