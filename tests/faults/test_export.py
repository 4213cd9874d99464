"""``umpc export`` on hostile folders (issue 23, items 2, 4 and 6). The spec a design.json
names is opened only inside the folder or under this machine's seal, and parsed only if
its sha256 is the design's: never echoed (``/etc/passwd``, a FIFO, a symlink, a secret
file). The folder is checked as ``report`` checks it (manifest, schema, self-consistency).
The export is an artifact set (staged, manifest last): a SIGKILL at any moment leaves the
old set, the new set, or a folder every reader refuses, never one that passes with files
of two designs; and the C pair carries the design's identity, which the source checks
against its header."""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.artifacts.publish import verify_folder
from umpc_cli.cli.app import main
from umpc_cli.errors import ArtifactError

SCALAR = """\
version: 1
name: scalar-{tag}
system: {{A: 1.2, B: 1}}
constraints:
  state: {{box: {{lower: [-10], upper: [10]}}}}
  input: {{box: {{lower: [-2], upper: [2]}}}}
disturbance:
  set: {{box: {{lower: [-0.1], upper: [0.1]}}}}
  distribution: {{type: uniform}}
cost: {{Q: 1, R: {R}, P: lqr}}
feedback: {{K: lqr}}
horizon: 3
controller: {{method: tube-rigid}}
simulation: {{x0: [1], steps: 5, runs: 10}}
"""
EXPORTED = ("controller.json", "umpc_controller.h", "umpc_controller.c")


@pytest.fixture(scope="module")
def designs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Two small designs (9 regions each) that differ in R only, each exported to C."""
    root = tmp_path_factory.mktemp("designs")
    out = {}
    for tag, R in (("a", 0.1), ("b", 0.2)):
        spec = root / f"{tag}.yaml"
        spec.write_text(SCALAR.format(tag=tag, R=R))
        folder = root / tag
        assert main(["design", str(spec), "-o", str(folder), "--quiet"]) == 0
        assert main(["export", str(folder), "--format", "c", "--quiet"]) == 0
        out[tag] = folder
    return out


SECRET = "TOPSECRET-1f3a: not for the CI log"


def _forge(folder: Path, edit) -> None:  # noqa: ANN001
    """Edit design.json with ``edit(doc)`` and update manifest.json's hash of it (a careful
    forger: the folder is consistent, only the key is out of reach)."""
    path = folder / "design.json"
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    m = json.loads((folder / "manifest.json").read_text())
    m["sets"]["design"]["files"]["design.json"] = hashlib.sha256(path.read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(m))


def _refused(folder: Path, capfd: pytest.CaptureFixture[str], *extra: str) -> str:
    """Run export as CI would (plain and --json): exit 2, the secret in neither stream."""
    said = ""
    for flags in ([], ["--json"]):
        assert main(["export", str(folder), *extra, *flags]) == 2
        out, err = capfd.readouterr()
        assert SECRET not in out + err and "root:" not in out + err, out + err
        said += out + err
    return said.replace("\n", " ")


def _copy(designs: dict[str, Path], tmp_path: Path, tag: str = "a") -> Path:
    folder = tmp_path / f"dir-{tag}"
    shutil.copytree(designs[tag], folder)
    return folder


@pytest.mark.parametrize("target", ["/etc/passwd", "/dev/zero", "secret", "fifo", "link",
                                    "../../../../../../../etc/passwd"])
def test_spec_file_outside_the_folder_is_never_read(
        target: str, designs: dict[str, Path], tmp_path: Path,
        capfd: pytest.CaptureFixture[str]) -> None:
    """design.json's spec_file pointed at a file the PR must not read: refused before it is
    opened (no seal), naming the field; the same with the forger's own seal copied from a
    genuine folder (it seals another design.json)."""
    folder = _copy(designs, tmp_path)
    (tmp_path / "secret").write_text(f"{SECRET}\nline: [2\n")
    os.mkfifo(tmp_path / "fifo")
    (folder / "link").symlink_to(tmp_path / "secret")
    named = {"secret": str(tmp_path / "secret"), "fifo": str(tmp_path / "fifo"),
             "link": "link"}.get(target, target)
    _forge(folder, lambda d: d.update(spec_file=named))
    said = _refused(folder, capfd)
    assert "field 'spec_file'" in said and "not read" in said, said


def test_spec_file_is_parsed_only_with_the_design_sha256(
        designs: dict[str, Path], tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """A spec inside the folder, the sealed spec edited since, a --spec of other bytes:
    refused unparsed (a YAML error would quote its lines), naming the field."""
    folder = _copy(designs, tmp_path)
    (folder / "spec.yaml").write_text(f"{SECRET}\nline: [2\n")
    _forge(folder, lambda d: d.update(spec_file="spec.yaml"))
    said = _refused(folder, capfd)
    assert "field 'spec_file'" in said and "not parsed" in said, said
    said = _refused(folder, capfd, "--spec", str(folder / "spec.yaml"))
    assert "--spec" in said and "not parsed" in said, said

    spec = tmp_path / "own.yaml"  # sealed by this machine, then changed under it
    spec.write_text(SCALAR.format(tag="a", R=0.1))
    own = tmp_path / "own"
    assert main(["design", str(spec), "-o", str(own), "--quiet"]) == 0
    spec.write_text(f"{SECRET}\nline: [2\n")
    said = _refused(own, capfd)
    assert "field 'spec_file'" in said and "not parsed" in said, said


def test_export_checks_the_folder_as_report_does(
        designs: dict[str, Path], tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """An edit the manifest does not vouch for, a design.json without manifest, and a
    consistent forgery whose sets contradict themselves: exit 2 naming the file/field."""
    folder = _copy(designs, tmp_path)
    doc = json.loads((folder / "design.json").read_text())
    doc["K"][0][0] += 1e-3
    (folder / "design.json").write_text(json.dumps(doc))
    assert "does not match manifest.json" in _refused(folder, capfd)
    (folder / "manifest.json").unlink()
    assert "not part of a complete artifact set" in _refused(folder, capfd)

    folder = _copy(designs, tmp_path, "b")
    _forge(folder, lambda d: d["K"][0].append(1.0))
    said = _refused(folder, capfd)
    assert "inconsistent artifact, field 'K'" in said, said


def _ids(folder: Path) -> dict[str, str]:
    """The design each exported file says it belongs to (64-bit prefix, hex)."""
    ids = {}
    if (folder / "controller.json").exists():
        ids["controller.json"] = json.loads(
            (folder / "controller.json").read_text())["design_sha256"][:16]
    for name in EXPORTED[1:]:
        if (folder / name).exists():
            m = re.findall(r"0x([0-9a-f]{16})ULL", (folder / name).read_text())
            ids[name] = m[0] if m else "none"
    return ids


def _cc() -> str:
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler (cc) on this machine")
    return cc


def test_c_pair_carries_the_design_and_a_mixed_pair_does_not_compile(
        designs: dict[str, Path], tmp_path: Path) -> None:
    a, b = designs["a"], designs["b"]
    ida, idb = set(_ids(a).values()), set(_ids(b).values())
    assert len(ida) == 1 and len(idb) == 1 and ida != idb, (ida, idb)
    cc = _cc()
    for h, c, ok in ((a, a, True), (b, a, False), (a, b, False)):
        mix = tmp_path / f"{h.name}{c.name}"
        mix.mkdir()
        shutil.copy(h / "umpc_controller.h", mix)
        shutil.copy(c / "umpc_controller.c", mix)
        r = subprocess.run([cc, "-std=c99", "-pedantic", "-Wall", "-Werror", "-c",
                            "umpc_controller.c", "-o", "x.o"], cwd=mix, capture_output=True,
                           text=True)
        assert (r.returncode == 0) == ok, r.stderr
        if not ok:
            assert "UMPC_DESIGN_ID" in r.stderr and "different exports" in r.stderr, r.stderr


def test_export_is_an_artifact_set(designs: dict[str, Path], tmp_path: Path) -> None:
    """The three files are listed in the manifest with their hashes; a json export after a
    c export removes the C pair of the set it replaces (never left unlisted beside it)."""
    out = tmp_path / "out"
    assert main(["export", str(designs["a"]), "--format", "c", "-o", str(out), "--quiet"]) == 0
    sets = verify_folder(out)
    assert sorted(sets["export"]["files"]) == sorted(EXPORTED)
    assert not list(out.glob(".staging-*"))
    assert main(["export", str(designs["b"]), "-o", str(out), "--quiet"]) == 0
    assert sorted(verify_folder(out)["export"]["files"]) == ["controller.json"]
    assert sorted(p.name for p in out.iterdir()) == ["controller.json", "manifest.json"]
    (out / "umpc_controller.h").write_text("/* by hand */\n")
    with pytest.raises(ArtifactError, match="not part of a complete artifact set"):
        verify_folder(out)


def _export(folder: Path, out: Path, env: dict[str, str] | None = None
            ) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "umpc_cli", "export", str(folder),
                             "--format", "c", "-o", str(out), "--quiet"],
                            env={**os.environ, **(env or {})}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


def _state(out: Path, ida: str, idb: str) -> str:
    """'old' / 'new' (a complete set of one design, accepted) or 'refused'; anything that
    passes with files of two designs fails the test."""
    try:
        verify_folder(out)
    except ArtifactError:
        return "refused"
    ids = _ids(out)
    assert sorted(ids) == sorted(EXPORTED), ids
    assert len(set(ids.values())) == 1, f"a torn export passes as complete: {ids}"
    return {ida: "old", idb: "new"}[ids["controller.json"]]


# atomic writes of the staging (the .h, the manifest), once all are staged, between the
# renames of the publish (after the first and after the last file)
POINTS = ["tmp-written:2", "tmp-written:4", "staged:1", "published-file:1", "published-file:3"]


def test_kill_during_export_never_leaves_a_torn_set(designs: dict[str, Path],
                                                    tmp_path: Path) -> None:
    """Design a's export in OUT, then design b's killed at each named point and after
    seeded delays: OUT holds a's set, b's set, or is refused; b's export run again (after
    the first kill inside the publish, and after the last kill) gives b's complete set."""
    a, b = designs["a"], designs["b"]
    ida, idb = _ids(a)["controller.json"], _ids(b)["controller.json"]
    old = tmp_path / "old"
    assert main(["export", str(a), "--format", "c", "-o", str(old), "--quiet"]) == 0
    assert _state(old, ida, idb) == "old"
    seen = []
    delays = np.random.default_rng(23).uniform(1.0, 8.0, 2)
    kills = [("point", p) for p in POINTS] + [("delay", float(d)) for d in delays]
    for k, (how, at) in enumerate(kills):
        out = tmp_path / f"out{k}"
        shutil.copytree(old, out)
        if how == "point":
            p = _export(b, out, {"UMPC_FAULT_AT": str(at)})
            assert p.wait(timeout=300) == -signal.SIGKILL, (at, p.stderr.read())
        else:
            p = _export(b, out)
            try:
                p.wait(timeout=at)
            except subprocess.TimeoutExpired:
                p.send_signal(signal.SIGKILL)
                p.wait()
        seen.append(_state(out, ida, idb))
        if k in (3, len(kills) - 1):
            p = _export(b, out)
            assert p.wait(timeout=300) == 0, p.stderr.read()
            assert _state(out, ida, idb) == "new"
            assert not list(out.glob(".staging-*")) and not list(out.glob(".*.tmp"))
    # the kills before the publish keep the old set; those inside it are refused
    assert seen[:5] == ["old"] * 3 + ["refused"] * 2, seen
