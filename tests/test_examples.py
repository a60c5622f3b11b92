"""The shipped example parts: they come from examples/make_parts.py and every one plans."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from conftest import REPO

PARTS = REPO / "examples" / "parts"
OPEN_PARTS = ["test_surface", "ski_mask", "low_curvature", "high_curvature"]


def test_shipped_parts_are_what_the_script_makes(tmp_path):
    subprocess.run([sys.executable, str(REPO / "examples" / "make_parts.py"), str(tmp_path)],
                   check=True, capture_output=True)
    made = sorted(p.name for p in tmp_path.glob("*.stl"))
    assert made == sorted(p.name for p in PARTS.glob("*.stl"))
    for name in made:
        assert (tmp_path / name).read_bytes() == (PARTS / name).read_bytes(), name


@pytest.mark.parametrize("strategy", ["isovscan", "zigzag"])
@pytest.mark.parametrize("part", OPEN_PARTS + ["closed_part"])
def test_every_example_plans(cli, tmp_path, part, strategy):
    extra = ["--view", "0,0,1"] if part == "closed_part" else []
    rep = tmp_path / "r.json"
    run = cli("plan", PARTS / f"{part}.stl", "--strategy", strategy, *extra, "--report", rep,
              "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    r = json.loads(rep.read_text())
    assert r["passes"] >= 2 and r["points"] > 100
    if strategy == "isovscan":
        assert r["flipped_faces"] == 0


def test_curvature_parts_keep_their_lscm_errors(cli, tmp_path):
    """The wave amplitudes were tuned to the paper's §4.4 values, e_LSCM 1.04 % (low
    curvature) and 3.14 % (high); a change of the flattening or of the parts shows here."""
    errors = {}
    for part in ("low_curvature", "high_curvature"):
        rep = tmp_path / f"{part}.json"
        assert cli("plan", PARTS / f"{part}.stl", "--report", rep, "-q", "-o", tmp_path / "p.csv").code == 0
        errors[part] = json.loads(rep.read_text())["e_lscm"]
    assert errors["low_curvature"] == pytest.approx(0.0104, abs=0.0015)
    assert errors["high_curvature"] == pytest.approx(0.0314, abs=0.0015)


def test_what_the_readme_commands_write_is_ignored_by_git():
    """Issue 28: .gitignore listed /prog.prg while the README writes PROG.prg and report.html."""
    import re

    readme = (REPO / "README.md").read_text()
    written = set(re.findall(r"(?:-o|--report|--html|--trajectory|>) ([\w.-]+\.(?:prg|json|html|csv))\b", readme))
    assert {"PROG.prg", "report.json", "report.html"} <= written
    ignored = set((REPO / ".gitignore").read_text().split())
    assert {f"/{name}" for name in written} <= ignored, sorted(f"/{n}" for n in written)


def test_run_job_is_the_main_command(cli, tmp_path):
    """Issue 29: postproc.run_job runs the main job without the command line: its files hold
    the program the command line writes, byte for byte, and its report the same coverage."""
    import postproc
    from postproc.errors import InputError

    part = REPO / "examples" / "parts" / "test_surface.stl"
    job = postproc.run_job(part, robot="melfa")
    assert list(job.files) == ["TESTSURFACE.prg"] and job.printed == ("TESTSURFACE.prg",)
    run = cli(part, "--robot", "melfa", "-q", "-o", tmp_path / "TESTSURFACE.prg", "--report", tmp_path / "r.json")
    assert run.code == 0, run.err
    assert job.files["TESTSURFACE.prg"] == (tmp_path / "TESTSURFACE.prg").read_text()
    assert job.report["coverage"] == json.loads((tmp_path / "r.json").read_text())["coverage"]
    assert "<html" in job.page()[:200] and not any(tmp_path.glob("*.html"))
    with pytest.raises(TypeError, match="unknown options: bogus"):
        postproc.run_job(part, bogus=1)
    with pytest.raises(InputError, match="--override 50.5 is not a whole percentage"):
        postproc.run_job(part, override=50.5)


def test_the_readme_is_short_and_its_links_resolve():
    """Issue 29: a README under 300 lines that links the guide's pages under docs/; every
    relative link of the README and of docs/ points at a file that is there."""
    import re

    readme = (REPO / "README.md").read_text()
    assert readme.count("\n") <= 300
    pages = set(re.findall(r"\]\((docs/[\w./-]+\.md)\)", readme))
    assert len(pages) >= 5
    for doc in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        for link in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", doc.read_text()):
            assert (doc.parent / link).exists(), (doc.name, link)
