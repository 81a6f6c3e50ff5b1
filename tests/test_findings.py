"""The committed results as documents: docs/findings.md is exactly what the template renders
from the committed tables, a changed table number changes it, and two tables that hold a
row of the same run file agree on every column they share (one run, one set of numbers)."""
import itertools
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sphstudy.study import findings
from sphstudy.study.findings import BEGIN, END, TABLES, FindingsError, Table, render, splice

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
TEMPLATE = ROOT / "workflow" / "report" / "findings.md.j2"
DOC = ROOT / "docs" / "findings.md"
README = ROOT / "README.md"
README_TEMPLATE = ROOT / "workflow" / "report" / "readme.md.j2"
# Columns a campaign names its row by, and the options it records that the summary (paper
# mode) leaves at their defaults: labels of a row, not numbers of its run
LABELS = {"name", "variant"}


def copy_tables(to):
    for rel in TABLES.values():
        (to / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(RESULTS / rel, to / rel)
    return to


def test_findings_are_rendered_from_the_committed_tables():
    text = render(TEMPLATE, RESULTS)
    assert text == DOC.read_text(), ("docs/findings.md differs from its template over the "
                                     "committed tables: `snakemake --cores 1 findings`")


def test_the_readme_findings_are_rendered_from_the_committed_tables():
    readme = README.read_text()
    assert splice(readme, render(README_TEMPLATE, RESULTS)) == readme, (
        "the README's findings block differs from its template: `snakemake --cores 1 findings`")


def test_splice_replaces_only_the_block():
    text = f"head\n{BEGIN}\nold\n{END}\ntail\n"
    assert splice(text, "new\n") == f"head\n{BEGIN}\nnew\n{END}\ntail\n"
    with pytest.raises(FindingsError, match="no block"):
        splice("head\ntail\n", "new\n")


def test_a_changed_table_number_changes_the_findings(tmp_path):
    results = copy_tables(tmp_path)
    summary = pd.read_csv(results / "summary.csv")
    row = (summary.scene == "cavity") & (summary.method == "isph") & (summary.n_particles == 3600)
    assert row.sum() == 1
    before = render(TEMPLATE, results)
    # a value whose rendering the findings do not hold yet, whatever the tables say
    value = next(v for v in (0.0765432, 0.0865432, 0.0965432, 0.0665432)
                 if f"{v:.3f} /" not in before)
    summary.loc[row, "ghia_u_rms"] = value
    summary.to_csv(results / "summary.csv", index=False)
    after = render(TEMPLATE, results)
    assert after != before
    assert f"{value:.3f} /" in after


def test_a_missing_row_or_column_stops_the_rendering_with_its_name(tmp_path):
    results = copy_tables(tmp_path)
    summary = pd.read_csv(results / "summary.csv")
    summary.drop(columns="ghia_v_rms").to_csv(results / "summary.csv", index=False)
    with pytest.raises(FindingsError, match="ghia_v_rms"):
        render(TEMPLATE, results)
    (results / "lattice.csv").unlink()
    with pytest.raises(FindingsError, match="lattice"):
        render(TEMPLATE, results)


def test_table_selection():
    t = Table("t", pd.DataFrame({"name": ["a", "b", "c"], "n": [400, 1600, 1600],
                                 "x": [1.0, 2.0, 3.0]}))
    assert t["b"].x == 2.0
    r = Table("r", pd.DataFrame({"name": ["a", "b", "c"], "u": [3.0, 1.0, 2.0],
                                 "v": [0.0, 5.0, 0.5]}))
    assert [row.name for row in r.ranked("u")] == ["b", "c", "a"]
    assert [row.name for row in r.ranked("u", "v")] == ["c", "a", "b"]   # by max(u, v)
    assert t.one(n=400).name == "a"
    c = Table("c", pd.DataFrame({"name": ["a", "b", "c", "d"], "u": [0.01, 0.03, 0.02, None],
                                 "v": [0.02, 0.01, 0.01, 0.0],
                                 "cpu_time_s": [9.0, 1.0, 4.0, 0.5]}))
    assert c.cheapest(0.02, "u", "v").name == "c"       # b too coarse, d has no u
    assert c.cheapest(0.03, "u", "v").name == "b"
    assert c.cheapest(0.005, "u", "v") is None
    assert [r.name for r in t.without(n=1600, x=2.0).by("name").values()] == ["a", "c"]
    assert [r.x for r in t.where(n=1600).by("name").values()] == [2.0, 3.0]
    s = c.spread("u")                       # d's missing u left out
    assert (s.n, s.min, s.max) == (3, 0.01, 0.03)
    assert s.mean == pytest.approx(0.02) and s.std == pytest.approx(0.01)
    with pytest.raises(FindingsError, match="no value"):
        c.where(name="d").spread("u")
    with pytest.raises(FindingsError, match="2 rows"):
        t.one(n=1600)
    with pytest.raises(FindingsError, match="not distinct"):
        t.by("n")
    with pytest.raises(FindingsError, match="no column 'y'"):
        assert t["a"].y is None   # not reached: the missing column raises


@pytest.mark.parametrize("value, filt, args, text", [
    (0.009123, "sig", (2,), "0.0091"), (1438.2, "sig", (4,), "1438"), (0.02449, "sig", (2,),
                                                                       "0.024"),
    (99.96, "sig", (2,), "100"), (0.0, "sig", (2,), "0"), (0.00151, "sci", (2,), "1.5e-3"),
    (1.69e6, "pow10", (3,), "1.69·10⁶"), (2.5e-5, "pow10", (2,), "2.5·10⁻⁵"),
    (0.0482, "pct", (2,), "4.8 %"), (3.14159, "fix", (2,), "3.14"),
    (72600.4, "thousands", (), "72,600")])
def test_number_formats(value, filt, args, text):
    assert getattr(findings, filt)(value, *args) == text


def test_an_empty_cell_is_not_printed():
    with pytest.raises(FindingsError, match="nan"):
        findings.sig(float("nan"))


def test_order_of_convergence():
    # e ~ dx^2 and dx ~ N^-1/2: N x4 halves dx and quarters e
    assert findings.order(4e-3, 1e-3, 1600, 6400) == pytest.approx(2.0)


def _run_tables():
    """{path: table} of every committed table that names its rows' run files."""
    out = {}
    for rel in sorted(set(TABLES.values())):
        frame = pd.read_csv(RESULTS / rel)
        if "file" in frame.columns:
            out[rel] = frame
    return out


def _same(a, b):
    if pd.isna(a) and pd.isna(b):
        return True
    if isinstance(a, (int, float, np.number)) and isinstance(b, (int, float, np.number)):
        return bool(np.isclose(a, b, rtol=1e-9, atol=0.0))
    return str(a) == str(b)


def test_tables_agree_on_every_run_they_share():
    tables = _run_tables()
    assert len(tables) >= 5
    disagreements = []
    for (p1, t1), (p2, t2) in itertools.combinations(tables.items(), 2):
        shared = sorted((set(t1.columns) & set(t2.columns)) - LABELS - {"file"})
        rows = t1.merge(t2, on="file", suffixes=("@1", "@2"))
        for _, r in rows.iterrows():
            for c in shared:
                if not _same(r[f"{c}@1"], r[f"{c}@2"]):
                    disagreements.append(f"{r['file']}: {c} {r[f'{c}@1']} in {p1}, "
                                         f"{r[f'{c}@2']} in {p2}")
    assert not disagreements, "\n".join(disagreements[:20])


def test_the_findings_rule_writes_the_document(tmp_path):
    """`snakemake findings` in a new folder renders the same document from the tables."""
    results = copy_tables(tmp_path / "results")
    shutil.copy(README, tmp_path / "README.md")
    r = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
                        "findings", "--cores", "1", "--config", f"results={results}"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (tmp_path / "docs" / "findings.md").read_text() == DOC.read_text()
    assert (tmp_path / "README.md").read_text() == README.read_text()
