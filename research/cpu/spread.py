"""How far the leaderboard's results move across instruction sets: ``python research/cpu/spread.py [--full]``.

Runs the quick suite (``--full``: the whole suite) with nothing cached, once natively and once under each
stand-in for another machine, each in a fresh process with its own result cache:

- ``numba-generic``: the compiled kernels built for numba's generic x86-64 target (``NUMBA_CPU_NAME=generic``,
  with its own ``NUMBA_CACHE_DIR``), as on a CPU whose features this one's build does not assume;
- ``openblas-sandybridge``, ``openblas-prescott``: OpenBLAS's kernels for older cores (``OPENBLAS_CORETYPE``; by
  hand only, never in tests or CI), whose sums run in another order than this machine's Haswell kernels;
- ``torch-default``: torch's scalar CPU kernels (``ATEN_CPU_CAPABILITY=default``) instead of its AVX2 ones.

It prints, per policy and stand-in, how many stored numbers differ from the native run's and the largest relative
difference, and writes the table to ``research/cpu/spread.txt`` (first line: the command).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

VARIANTS = {
    "native": {},
    "numba-generic": {"NUMBA_CPU_NAME": "generic"},
    "openblas-sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"},
    "openblas-prescott": {"OPENBLAS_CORETYPE": "Prescott"},
    "torch-default": {"ATEN_CPU_CAPABILITY": "default"},
}


def _run(variant: str, extra: dict[str, str], folder: Path, full: bool) -> dict:
    env = {**os.environ, **extra, "SBW_GYM_CACHE": str(folder / f"cache-{variant}")}
    if "NUMBA_CPU_NAME" in extra:
        env["NUMBA_CACHE_DIR"] = str(folder / f"numba-{variant}")
    out = folder / variant
    command = [sys.executable, "-m", "leaderboard.cli", *([] if full else ["--quick"]), "--no-cache", "--no-plots"]
    command += ["--no-html", "--no-progress", "--out", str(out)]
    subprocess.run(command, env=env, check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    document = json.loads((out / "results.json").read_text())
    return {(e["policy"], e["scenario"], e["seed"]): e["metrics"] for e in document["episodes"]}


def main() -> int:
    """Console entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the whole suite, not the quick one")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        runs = {v: _run(v, extra, Path(folder), args.full) for v, extra in VARIANTS.items()}
    native = runs["native"]
    policies = sorted({k[0] for k in native})
    lines = [
        "python research/cpu/spread.py" + (" --full" if args.full else ""),
        "",
        "| policy | " + " | ".join(v for v in VARIANTS if v != "native") + " |",
        "|---|" + "---:|" * (len(VARIANTS) - 1),
    ]
    for policy in policies:
        cells = []
        for variant in (v for v in VARIANTS if v != "native"):
            other = runs[variant]
            differing, worst = 0, 0.0
            for key, metrics in native.items():
                if key[0] != policy:
                    continue
                for name, value in metrics.items():
                    theirs = other.get(key, {}).get(name)
                    if theirs != value:
                        differing += 1
                        if theirs is not None and value:
                            worst = max(worst, abs(theirs - value) / abs(value))
            cells.append("same bits" if differing == 0 else f"{differing} differ, up to {worst:.1e}")
        lines.append(f"| `{policy}` | " + " | ".join(cells) + " |")
    text = "\n".join(lines) + "\n"
    print(text)
    Path(__file__).with_name("spread.txt").write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
