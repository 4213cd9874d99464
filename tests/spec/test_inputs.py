"""What a spec reads besides itself: file hashes, disturbance law, initial state."""

from __future__ import annotations

import hashlib
from pathlib import Path

from umpc_cli.spec import load_document
from umpc_cli.spec.inputs import disturbance_law, initial_state_law, input_hashes

GOOD = Path(__file__).resolve().parents[1] / "data" / "good_specs"


def test_samples_file_is_hashed() -> None:
    loaded = load_document(GOOD / "samples.yaml")
    digest = hashlib.sha256((GOOD / "w_samples.npy").read_bytes()).hexdigest()
    assert input_hashes(loaded.doc.data, loaded.folder) == {"w_samples.npy": digest}
    law = disturbance_law(loaded.doc.data)
    assert law["distribution"] == {"type": "samples", "file": "w_samples.npy"}


def test_point_x0_and_no_files() -> None:
    loaded = load_document(Path(__file__).resolve().parents[2] / "configs" / "thesis"
                           / "ch7_mwps_double_integrator.yaml")
    data = loaded.doc.data
    assert input_hashes(data, loaded.folder) == {} and initial_state_law(data) == [-8, 0]
