"""scripts/compare_plants.py: the table of `ilc compare` summaries of several
plants, checked on hand-made summaries whose numbers are known."""
import json
import pathlib
import subprocess
import sys

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "compare_plants.py"


def summary(paper_last, norm_last, reaching, ratio_met):
    def method(values):
        return {"iterations": [{"tip_x_rms_mm": v} for v in values]}
    return {
        "heights": [{"height_m": 6.1, "methods": {
            "paper": method([2.0, 0.4] + [paper_last] * 19),
            "norm_optimal": method([2.0, 0.3, 0.2, 0.05] + [norm_last] * 17),
            "constrained": method([2.0] + [0.25] * 20),
            "zv": method([1.9]), "zvd": method([1.8])}}],
        "targets": [
            {"height_m": 6.1, "target": "norm-optimal reaches the paper's final RMS within 3 iterations",
             "first_iteration_reaching": reaching, "met": reaching <= 3},
            {"height_m": 6.1, "target": "norm-optimal final RMS at most half the paper's",
             "ratio": norm_last / paper_last, "met": ratio_met}]}


def test_one_row_per_plant_and_height_with_the_claims(tmp_path):
    for name, s in {"a": summary(0.28, 0.02, 2, True), "b": summary(0.3, 0.2, 5, False)}.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text(json.dumps(s))
    md = tmp_path / "table.md"
    out = subprocess.run([sys.executable, str(SCRIPT), f"cal={tmp_path / 'a'}",
                          f"spec={tmp_path / 'b'}", "--markdown", str(md)],
                         capture_output=True, text=True, check=True).stdout
    rows = [line for line in md.read_text().splitlines() if line.startswith("| cal") or
            line.startswith("| spec")]
    assert len(rows) == 2
    assert rows[0] == ("| cal | 6.1 | 2.000 / 0.400 / 0.280 | 0.300 / 0.050 / 0.020 | 0.250 | "
                       "1.900 | 1.800 | 2 (met) | 0.071 (met) |")
    assert "5 (MISSED)" in rows[1] and "0.667 (MISSED)" in rows[1]
    assert "last = iteration 20" in out


def test_a_missing_summary_is_named(tmp_path):
    r = subprocess.run([sys.executable, str(SCRIPT), f"x={tmp_path / 'nope'}"],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "nope" in r.stderr and "summary.json" in r.stderr
