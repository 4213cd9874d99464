"""Faults: tampered, truncated and foreign chunks, crashes at seeded moments, a full disk,
a read-only folder, concurrent runs. Each ends in the same artifacts as an undisturbed run
or in one clear refusal."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from umpc_cli.artifacts.runs import RECORD, arrays_sha256

ROOT = Path(__file__).resolve().parents[2]
EX1 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
CH7 = ROOT / "configs" / "thesis" / "ch7_mwps_double_integrator.yaml"


def chunk_files(out: Path, command: str) -> list[Path]:
    return sorted(out.glob(f".chunks/{command}-*/chunk-*.npz"))


def rewrite_chunk(path: Path, edit, *, reseal: bool = True, record: dict | None = None,  # noqa: ANN001
                  sign: bool = False) -> None:
    """Change a chunk file's arrays with ``edit(arrays)``; ``reseal`` recomputes its
    checksum and shapes (a careful forger), ``record`` overrides record fields; ``sign``
    also recomputes the MAC with this machine's key (what no forger can do: it reaches the
    checks behind the MAC, the counts and shapes)."""
    with np.load(path) as data:
        arrays = {k: np.asarray(data[k]) for k in data.files}
    rec = json.loads(str(arrays.pop(RECORD)))
    edit(arrays)
    if reseal:
        rec["sha256"] = arrays_sha256(arrays)
        rec["arrays"] = {k: [list(a.shape), a.dtype.str] for k, a in arrays.items()}
    rec.update(record or {})
    if sign:
        from umpc_cli.artifacts.keys import mac
        from umpc_cli.artifacts.runs import _signed

        rec["mac"] = mac(_signed(rec))
    np.savez(path, **arrays, **{RECORD: np.array(json.dumps(rec))})


def same_artifacts(a: Path, b: Path, *names: str) -> None:
    """Arrays bitwise equal (but the measured solve times); JSON equal except timings and
    creation times."""
    for name in names:
        if name.endswith(".npz"):
            with np.load(a / name) as x, np.load(b / name) as y:
                assert sorted(x.files) == sorted(y.files), name
                for k in x.files:
                    if k.endswith("time_s"):
                        continue
                    assert np.array_equal(x[k], y[k], equal_nan=True), (name, k)
        else:
            assert strip(json.loads((a / name).read_text())) == strip(
                json.loads((b / name).read_text())), name


def strip(doc):  # noqa: ANN001, ANN201
    """A JSON document without what differs between runs by nature: timings, dates."""
    if isinstance(doc, dict):
        return {k: strip(v) for k, v in doc.items()
                if k not in ("timings_s", "created", "profile_s", "provenance")
                and not k.endswith("time_s")}
    if isinstance(doc, list):
        return [strip(v) for v in doc]
    return doc
