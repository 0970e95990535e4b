"""The placeholder simulator page renders and offers only valid disturbances."""
import json
from pathlib import Path

from streamlit.testing.v1 import AppTest

APP = str(Path(__file__).resolve().parents[1] / "app.py")


def test_app_simulates_each_vessel_without_errors():
    at = AppTest.from_file(APP, default_timeout=180).run()
    assert not at.exception and not at.error
    for vessel in ("mariner", "otter"):
        at.selectbox[0].set_value(vessel).run()
        kinds = at.selectbox[2].options
        assert ("current" in kinds) == (vessel == "otter")
        at.selectbox[2].set_value(kinds[-1]).run()
        assert not at.exception and not at.error
        fig = json.loads(at.get("plotly_chart")[0].proto.spec)
        names = [tr.get("name") for tr in fig["data"]]
        assert "track" in names and "disturbed" in names
        if len(at.get("plotly_chart")) > 1:          # a shipped twin exists for this pair
            score = json.loads(at.get("plotly_chart")[1].proto.spec)
            assert score["data"][0]["name"] == "twin score" and score["layout"]["shapes"]
