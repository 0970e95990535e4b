from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MSS_DATA = ROOT / "tests" / "data" / "mss"     # MSS reference trajectories, kept with the tests (data)


@pytest.fixture(scope="session")
def validation_dir() -> Path:
    """The MSS reference trajectories; missing files fail the tests that need them (never a skip)."""
    missing = [n for n in ("mariner_zigzag_20_20.csv", "remus100_open_loop.csv", "otter_open_loop.csv")
               if not (MSS_DATA / n).is_file()]
    assert not missing, f"MSS reference data missing from {MSS_DATA}: {', '.join(missing)}"
    return MSS_DATA
