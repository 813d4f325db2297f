"""bench/__main__.py: running some benches replaces their rows in results.json and keeps the
others', each row saying when and at which commit it was measured."""

from __future__ import annotations

import json
import types

import bench.__main__ as bench_main


def _fake(rows: dict[str, float]):
    def import_module(name: str):
        bench = name.rsplit("_", 1)[-1]
        return types.SimpleNamespace(
            run=lambda: [{"name": f"{bench} x", "value": rows[bench], "unit": "ms"}]
        )

    return import_module


def test_a_partial_run_keeps_the_other_benches_rows(tmp_path, monkeypatch):
    monkeypatch.setattr(bench_main, "HERE", tmp_path)
    values = {"frame": 1.0, "ocean": 2.0}
    monkeypatch.setattr(bench_main.importlib, "import_module", _fake(values))
    assert bench_main.main(["frame", "ocean"]) == 0
    values.update(frame=3.0)
    assert bench_main.main(["frame"]) == 0
    rows = json.loads((tmp_path / "results.json").read_text())
    assert sorted((r["bench"], r["value"]) for r in rows) == [("frame", 3.0), ("ocean", 2.0)]
    assert all(r["commit"] and r["date"] for r in rows)


def test_unreadable_results_start_afresh(tmp_path, monkeypatch):
    monkeypatch.setattr(bench_main, "HERE", tmp_path)
    (tmp_path / "results.json").write_text("{not json")
    monkeypatch.setattr(bench_main.importlib, "import_module", _fake({"frame": 1.0}))
    assert bench_main.main(["frame"]) == 0
    assert [r["bench"] for r in json.loads((tmp_path / "results.json").read_text())] == ["frame"]
