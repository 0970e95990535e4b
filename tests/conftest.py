import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def shared_dir() -> Path:
    """The project's shared/ folder (beside the checkout), or $ODDIT_SHARED."""
    return Path(os.environ.get("ODDIT_SHARED", ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def validation_dir() -> Path:
    d = shared_dir() / "reference" / "validation"
    if not d.is_dir():
        pytest.skip(f"MSS validation trajectories not found at {d}")
    return d
