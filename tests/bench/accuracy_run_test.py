"""bench/accuracy/run.py on the two smallest cases of the manifest, with Open3D's HPR: the report
lists them in manifest order whatever --jobs, and --reuse-hpr gives the same tables from the first
run's sweeps, refusing a folder whose sweep is missing or was made on other points.

POINTVIS_CLI names the built `pointvis` (tests/CMakeLists.txt)."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
RUN = ROOT / "bench" / "accuracy" / "run.py"
CASES = "spot-10k-256,dragon-10k-sparse"  # in the manifest: dragon-10k-sparse comes first


def run(tmp_path, doc, *extra):
    return subprocess.run([sys.executable, str(RUN), "--pointvis", os.environ["POINTVIS_CLI"], "--out",
                           str(tmp_path / "out"), "--doc", str(tmp_path / doc), "--cases", CASES, "--no-images",
                           "--quiet", *extra], capture_output=True, text=True)


def section(doc, title):
    """The lines of one '## ' section of the report."""
    lines = doc.splitlines()
    start = lines.index(title)
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    return lines[start:end]


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("accuracy")
    result = run(tmp_path, "first.md", "--jobs", "2")
    assert result.returncode == 0, result.stderr
    return tmp_path


def test_the_report_lists_the_cases_in_manifest_order_with_hpr_beside_ours(first_run):
    f1 = section((first_run / "first.md").read_text(), "## Point F1")
    rows = [line.split(" | ")[0].lstrip("| ") for line in f1 if line.startswith("| dragon") or line.startswith("| spot")]
    assert rows == ["dragon-10k-sparse", "spot-10k-256"]
    for name in ("dragon-10k-sparse", "spot-10k-256"):
        sweep = json.loads((first_run / "out" / name / "hpr_sweep.json").read_text())
        assert sweep["exponents"] == "1.5:4.5:0.5"
        assert sweep["best"] in sweep["f1"] and len(sweep["f1"]) == 7
        assert max(sweep["f1"].values()) == sweep["f1"][sweep["best"]]
        assert 0.5 < sweep["f1"][sweep["best"]] < 1


def test_reused_sweeps_give_the_same_tables(first_run):
    result = run(first_run, "reused.md", "--reuse-hpr")
    assert result.returncode == 0, result.stderr
    first, reused = (first_run / "first.md").read_text(), (first_run / "reused.md").read_text()
    assert "--reuse-hpr" in reused.splitlines()[2] and "--reuse-hpr" not in first.splitlines()[2]
    for title in ("## Point F1", "## Precision and recall", "## Open3D HPR: mean F1 over the radius sweep"):
        assert section(first, title) == section(reused, title)


def test_reuse_refuses_a_sweep_made_on_other_points(first_run):
    path = first_run / "out" / "spot-10k-256" / "hpr_sweep.json"
    kept = path.read_text()
    sweep = json.loads(kept)
    sweep["points_sha256"] = "0" * 64
    path.write_text(json.dumps(sweep))
    try:
        result = run(first_run, "refused.md", "--reuse-hpr")
    finally:
        path.write_text(kept)
    assert result.returncode != 0
    assert "spot-10k-256/points.ply is not the cloud HPR was swept on" in result.stderr
    assert not (first_run / "refused.md").exists()


def test_reuse_refuses_a_folder_without_a_sweep(tmp_path):
    result = run(tmp_path, "none.md", "--reuse-hpr")
    assert result.returncode != 0
    assert "holds no HPR sweep" in result.stderr


def test_regenerating_keeps_the_hand_written_sections(first_run):
    doc = first_run / "kept.md"
    first = (first_run / "first.md").read_text().splitlines()
    at = first.index("## Point F1")
    hand = ["## A change on some day", "", "What it measured, by hand.", ""]
    doc.write_text("\n".join(first[:at] + hand + first[at:]) + "\n")
    result = run(first_run, "kept.md", "--reuse-hpr")
    assert result.returncode == 0, result.stderr
    regenerated = doc.read_text()
    assert regenerated.count("## A change on some day") == 1
    assert "What it measured, by hand." in regenerated
    assert regenerated.index("## A change on some day") < regenerated.index("## Point F1")
    # A --note replaces them.
    note = first_run / "note.md"
    note.write_text("## Another note\n\nIts text.\n")
    result = run(first_run, "kept.md", "--reuse-hpr", "--note", str(note))
    assert result.returncode == 0, result.stderr
    replaced = doc.read_text()
    assert "## Another note" in replaced and "## A change on some day" not in replaced
