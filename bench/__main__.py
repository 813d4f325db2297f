"""Run the benchmarks, print one table, write bench/results.json.

Each bench/bench_*.py exposes run() -> list of {name, value, unit, baseline?, ratio?}; a ratio
compares with a peer or baseline measured in the same run. `python -m bench core ibl` runs some:
their rows in results.json are replaced, the other benches' rows kept. Every row says when and
at which commit it was measured.
"""

from __future__ import annotations

import importlib
import json
import logging
import subprocess
import sys
import time
import traceback
from pathlib import Path

from rich.console import Console
from rich.table import Table

HERE = Path(__file__).parent


def main(argv: list[str]) -> int:
    logging.basicConfig(level=logging.WARNING)
    names = argv or sorted(p.stem[len("bench_") :] for p in HERE.glob("bench_*.py"))
    console = Console()
    measured = {"commit": _commit(), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    entries: list[dict] = []
    failed = []
    for name in names:
        t0 = time.perf_counter()
        console.print(f"[bold]bench {name}[/bold] ...")
        try:
            rows = importlib.import_module(f"bench.bench_{name}").run()
        except Exception:  # noqa: BLE001 - one failing bench must not hide the others
            traceback.print_exc()
            failed.append(name)
            continue
        for row in rows:
            entries.append({"bench": name, **row, **measured})
        console.print(f"  done in {time.perf_counter() - t0:.1f} s")
    table = Table(title="seacabin bench")
    for col in ("bench", "name", "value", "unit", "baseline", "ratio"):
        table.add_column(col)
    for e in entries:
        baseline = e.get("baseline")
        ratio = e.get("ratio")
        table.add_row(
            e["bench"],
            e["name"],
            f"{e['value']:.4g}",
            e["unit"],
            "" if baseline is None else str(baseline),
            "" if ratio is None else f"{ratio:.3g}",
        )
    console.print(table)
    ran = {e["bench"] for e in entries}
    kept = [e for e in _previous_results() if e.get("bench") not in ran]
    (HERE / "results.json").write_text(json.dumps(kept + entries, indent=1) + "\n")
    console.print(f"wrote {HERE / 'results.json'}")
    if failed:
        console.print(f"[red]failed: {', '.join(failed)}[/red]")
    return 1 if failed else 0


def _previous_results() -> list[dict]:
    try:
        rows = json.loads((HERE / "results.json").read_text())
    except (OSError, ValueError):  # none yet, or unreadable: start afresh
        return []
    return [r for r in rows if isinstance(r, dict)] if isinstance(rows, list) else []


def _commit() -> str:
    """The measured tree's commit, "+" when it has uncommitted changes (but to the results)."""
    root = HERE.parent
    changes = [":(exclude)bench/results.json"]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", *changes],
            cwd=root,
            capture_output=True,
            text=True,
        ).stdout.strip()
    except OSError:
        return "unknown"
    return (head or "unknown") + ("+" if dirty else "")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
