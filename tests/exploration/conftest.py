import pathlib

import pytest
import yaml

TABLE = pathlib.Path(__file__).parents[2] / "rules" / "exploration" / "paper.yaml"


@pytest.fixture
def table() -> dict:
    return yaml.safe_load(TABLE.read_text())
