"""Results are written atomically: the old file or the new one, never half of one."""

import os

import pytest

from rmfc.app.files import write_atomically
from rmfc.app.report import table_markdown


def test_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "metrics.json"
    write_atomically(target, b"old")
    write_atomically(target, b"new")
    assert target.read_bytes() == b"new"
    assert sorted(os.listdir(target.parent)) == ["metrics.json"]
    assert oct(target.stat().st_mode & 0o777) != oct(0o600)


def test_a_failed_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "table.md"
    write_atomically(target, b"old")
    with pytest.raises(TypeError):
        write_atomically(target, "not bytes")
    assert target.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["table.md"]


def test_table_has_one_row_per_run_with_the_rounded_numbers():
    record = {
        "load_kg": 8.0, "N": 2, "sensor": "physical",
        "peak_error_mm": {"x": 0.2494, "y": 0.4261, "z": 0.9271, "norm": 1.0466},
        "rms_error_mm": 0.378, "final_error_mm": 0.02161, "peak_orientation_error_deg": 0.571,
        "force_tracking_rms_ratio": 0.0414,
    }
    rows = [line for line in table_markdown([record]).splitlines() if line.startswith("| 8 kg")]
    assert rows == ["| 8 kg | 2 | physical | 0.249 | 0.426 | 0.927 | 1.047 | 0.378 | 0.0216 | 0.571 | 0.041 |"]
