"""coop/study.py: a tiny study of two variants of the short scenario, run on 2 processes.

Checks the files it writes (table.md, table.csv, figure.png, STUDIES.md's section), that the
table's figures are the runs' metrics.json, and the one-sentence errors of `coop study`.
"""

import csv
import json
from pathlib import Path

import pytest

from coop.cli import main
from coop.errors import ConfigError
from coop.scenario import load_scenario
from coop.study import Variant, run_study, run_variants, update_studies_md

SHORT = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "short.toml")


def test_tiny_study_writes_its_files_and_rows(tmp_path):
    variants = [Variant("observer", {"velocity": "observer"}, {"velocity": "observer"}),
                Variant("difference-q200", {"velocity": "difference, 200 counts/deg"},
                        {"velocity": "difference", "sensing__encoder_counts_per_deg": 200.0})]
    md_path = tmp_path / "STUDIES.md"
    res = run_study("tiny", SHORT, tmp_path / "studies", jobs=2, variants=variants,
                    progress=False, studies_md=md_path, command="coop study tiny")
    d = tmp_path / "studies" / "tiny"
    for f in ("table.md", "table.csv", "figure.png"):
        assert (d / f).stat().st_size > 0, f
    with open(d / "table.csv") as f:
        rows = list(csv.reader(f))
    assert len(rows) == 3 and rows[0][0] == "velocity" and rows[0][-1] == "object_held"
    assert [r[0] for r in rows[1:]] == ["observer", "difference, 200 counts/deg"]
    assert len(rows[0]) == 1 + 4 * len(SHORT.robot_names) + 1
    for v, row in zip(variants, rows[1:]):
        m = json.loads((d / "runs" / v.label / "metrics.json").read_text())
        assert not (d / "runs" / v.label / "truth.npz").exists()
        a465 = m["robots"]["a465"]
        assert float(row[1]) == pytest.approx(a465["force_rms_err_N"], abs=1e-3)
        assert float(row[4]) == pytest.approx(a465["torque_chatter_Nm_s"], abs=0.1)
        assert row[-1] == str(m["object_held"]) == "True"
    # quantized differences chatter far more than the observer
    assert float(rows[2][4]) > 10 * float(rows[1][4])
    text = md_path.read_text()
    assert text.count("<!-- study:tiny -->") == 1 and "coop study tiny" in text
    assert res["rows"] == rows[1:]


def test_studies_md_section_is_replaced_not_duplicated(tmp_path):
    p = tmp_path / "STUDIES.md"
    update_studies_md(p, "a", "first")
    update_studies_md(p, "b", "other")
    update_studies_md(p, "a", "second")
    text = p.read_text()
    assert text.count("<!-- study:a -->") == 1 and "second" in text and "first" not in text
    assert text.index("<!-- study:a -->") < text.index("<!-- study:b -->")


def test_wrong_arguments_are_one_sentence_exit_2(tmp_path, capsys):
    assert main(["study", "nonsense", "--out", str(tmp_path)]) == 2
    assert main(["study", "velocity", "--jobs", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("coop: error:") == 2 and "Traceback" not in err
    with pytest.raises(ConfigError):
        run_variants(SHORT, [Variant("x", {}), Variant("x", {})], tmp_path)
