"""``umpc report DIR``: sections for what DIR holds, figures as inline SVG with axes, a
self-contained page, deterministic output, clear exit-2 errors naming the file."""

from __future__ import annotations

import json
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.report.html import build_report, load_bundle
from umpc_cli.report.sections import _bounds, _plane

from . import EX1, ch7_certificate, cli, ex1_artifacts, ex1_comparison, reseal


@pytest.fixture(scope="module")
def full(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return ex1_comparison(ex1_artifacts(tmp_path_factory.mktemp("full"), runs=50), runs=10)


@pytest.fixture(scope="module")
def cert(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return ch7_certificate(tmp_path_factory.mktemp("ch7"), missions=200)


def _subset(src: Path, dst: Path, *names: str) -> Path:
    dst.mkdir(parents=True, exist_ok=True)
    for n in (*names, "manifest.json"):
        shutil.copy(src / n, dst / n)
    return reseal(dst)  # the sets of files not copied drop out


def _sections(html: str) -> list[str]:
    return re.findall(r'<section id="([a-z-]+)"', html)


def _figures(html: str) -> dict[str, str]:
    return dict(re.findall(r'<figure id="fig-([^"]+)" class="report-figure">\s*(<svg.*?</svg>)',
                           html, flags=re.S))


@pytest.mark.parametrize(("names", "expected"), [
    (("design.json",), ["overview", "summary", "checks", "sets", "solver"]),
    (("simulation.json",), ["overview", "summary", "checks", "violations", "value", "solver"]),
    (("simulation.json", "trajectories.npz"),
     ["overview", "summary", "checks", "trajectories", "tube", "violations", "value",
      "solver"]),
    (("comparison.json",), ["overview", "summary", "domains", "value"]),
    (("design.json", "simulation.json", "trajectories.npz", "comparison.json"),
     ["overview", "summary", "checks", "sets", "trajectories", "tube", "domains", "violations",
      "value", "solver"]),
])
def test_sections_follow_the_folder(full: Path, tmp_path: Path, names: tuple[str, ...],
                                    expected: list[str]) -> None:
    folder = _subset(full, tmp_path / "sub", *names)
    res = build_report(folder)
    html = res.path.read_text()
    assert res.path == folder / "report.html"
    assert res.sections == expected == _sections(html)
    assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == []  # atomic write


def test_certificate_section(cert: Path) -> None:
    res = build_report(_subset(cert, cert / "only", "certificate.json"))
    html = res.path.read_text()
    assert res.sections == ["overview", "summary", "certificate"]
    doc = json.loads((cert / "certificate.json").read_text())
    assert f"{doc['lower_bound']:.6g}" in html and f"{doc['threshold']:.6g}" in html
    assert ("certified: lower bound ≥ threshold" if doc["certified"] else "NOT certified") in html
    assert "stagewise" in _figures(html)
    # long text wraps (a nowrap cell pushed the page sideways) and data reads as JSON
    nowrap = re.findall(r'<td class="num">([^<]*)</td>', html)
    assert nowrap and max(len(t) for t in nowrap) <= 40, max(nowrap, key=len)
    assert "{'" not in html and "{&#39;" not in html


def test_every_figure_is_an_svg_with_axes(full: Path, cert: Path) -> None:
    for folder in (full, cert):
        html = build_report(folder).path.read_text()
        figs = _figures(html)
        assert len(figs) == html.count('class="report-figure"') > 0
        for key, svg in figs.items():
            root = ET.fromstring(svg)  # well-formed
            assert root.tag.endswith("svg"), key
            assert 'id="axes_1"' in svg and "<path" in svg, key
            assert len(svg) > 5000, key
    figs = _figures(build_report(full).path.read_text())
    assert {"sets", "trajectories", "inputs", "tube", "domains", "violations", "value",
            "value-compare"} <= set(figs)


def test_page_is_self_contained_and_escaped(full: Path, tmp_path: Path) -> None:
    folder = _subset(full, tmp_path / "esc", "design.json")
    doc = json.loads((folder / "design.json").read_text())
    doc["checks"][0]["detail"] = "<script>alert(1)</script>"
    (folder / "design.json").write_text(json.dumps(doc))
    html = build_report(reseal(folder)).path.read_text()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "<script" not in html and "<link" not in html and "@import" not in html
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", html)
    assert not re.search(r"url\(\s*['\"]?(https?:|//)", html)


def test_report_is_deterministic(full: Path) -> None:
    first = build_report(full).path.read_bytes()
    assert build_report(full).path.read_bytes() == first


def test_json_output(full: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli("report", full, "--json") == 0
    out = json.loads(capsys.readouterr().out)
    assert out == {"report": str(full / "report.html"), "sections": _sections(
        (full / "report.html").read_text())}


def _fails(capsys: pytest.CaptureFixture[str], folder: Path, *needles: str) -> None:
    assert cli("report", folder) == 2
    err = capsys.readouterr().err.replace("\n", "")
    for n in needles:
        assert n in err, err
    assert "Traceback" not in err


def test_missing_or_empty_folder_is_bad_input(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    _fails(capsys, tmp_path / "nope", "BadInputError", "no such directory")
    (tmp_path / "empty").mkdir()
    _fails(capsys, tmp_path / "empty", "BadInputError", "no artifact")


@pytest.mark.parametrize("damage", ["truncated", "wrong-kind", "missing-field", "bad-npz"])
def test_corrupted_artifact_names_the_file(full: Path, tmp_path: Path, damage: str,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    folder = _subset(full, tmp_path / damage, "design.json", "simulation.json",
                     "trajectories.npz")
    sim = folder / "simulation.json"
    if damage == "truncated":
        sim.write_text(sim.read_text()[:200])
        needles = ["simulation.json", "invalid JSON"]
    elif damage == "wrong-kind":
        sim.write_text((folder / "design.json").read_text())
        needles = ["simulation.json", "kind"]
    elif damage == "missing-field":
        doc = json.loads(sim.read_text())
        del doc["solver"]
        sim.write_text(json.dumps(doc))
        needles = ["simulation.json", "solver"]
    else:
        (folder / "trajectories.npz").write_bytes(b"PK\x03\x04 not a zip")
        needles = ["trajectories.npz", "corrupted"]
    _fails(capsys, folder, "ArtifactError", "does not match manifest.json")
    _fails(capsys, reseal(folder), "ArtifactError", *needles)
    assert not (folder / "report.html").exists()


def _with_constraints(full: Path, folder: Path) -> Path:
    """design.json plus the normalized constraint rows (field ``constraints``)."""
    from umpc_cli.spec import load_problem

    Y = load_problem(EX1).stage_constraints()
    folder = _subset(full, folder, "design.json", "simulation.json", "trajectories.npz")
    doc = json.loads((folder / "design.json").read_text())
    doc["constraints"] = {"C": Y.C.tolist(), "D": Y.D.tolist(), "labels": list(Y.labels)}
    (folder / "design.json").write_text(json.dumps(doc))
    return reseal(folder)


def test_tightened_sets_from_f_and_the_constraint_rows(full: Path, tmp_path: Path) -> None:
    folder = _with_constraints(full, tmp_path / "rows")
    b = load_bundle(folder)
    plane = _plane(b.design)
    A, bX = plane.X  # state rows of thesis Ex. 3.1: |x|∞ ≤ 100, x₂ ≤ 2
    from umpc_cli.report.figures import polygon

    V = polygon(A, bX, (np.full(2, -1e3), np.full(2, 1e3)))
    assert np.allclose(np.sort(V[:, 0]), [-100, -100, 100, 100])
    assert np.allclose(np.sort(V[:, 1]), [-100, -100, 2, 2])
    f = np.asarray(b.design["tightening"]["f"])
    assert len(plane.layers) == f.shape[0]
    for k, _, bk in plane.layers:  # 𝒳_k = {x : c_iᵀx ≤ 1 − f_(k,i)} on the 5 state rows
        assert np.allclose(bk, 1 - f[k, :5])
    top = [polygon(Ak, bk, (np.full(2, -1e3), np.full(2, 1e3)))[:, 1].max()
           for _, Ak, bk in plane.layers]
    assert np.allclose(top, 2 * (1 - f[:, 4]))  # x₂ ≤ 2 tightened by f_(k, x₂≤2)
    assert _bounds(b.design, "state", 2) == [(-100.0, 100.0), (-100.0, 2.0)]
    assert _bounds(b.design, "input", 1) == [(-1.0, 1.0)]
    res = build_report(folder)
    assert "tightened" in _figures(res.path.read_text())
    assert "are not drawn" not in res.path.read_text()


def test_without_constraint_rows_the_report_says_so(full: Path, tmp_path: Path) -> None:
    """An older design.json without ``constraints`` still gives a report, with a note."""
    folder = _subset(full, tmp_path / "plain", "design.json")
    doc = json.loads((folder / "design.json").read_text())
    doc.pop("constraints", None)
    (folder / "design.json").write_text(json.dumps(doc))
    html = build_report(reseal(folder)).path.read_text()
    assert "tightened" not in _figures(html)
    assert "carries no constraint rows" in html
