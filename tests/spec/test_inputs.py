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
    assert input_hashes(loaded) == {"w_samples.npy": digest}
    assert disturbance_law(loaded)["distribution"] == {"type": "samples", "file": "w_samples.npy"}


def test_point_x0_and_no_files() -> None:
    loaded = load_document(Path(__file__).resolve().parents[2] / "configs" / "thesis"
                           / "ch7_mwps_double_integrator.yaml")
    assert input_hashes(loaded) == {} and initial_state_law(loaded) == [-8, 0]
