"""Figures that must not mislead: twin variants kept apart in the boxplots."""
import pandas as pd

from oddit.eval.plots import metric_boxplot


def _runs(twins_of_otter):
    rows = []
    for i, twin in enumerate(twins_of_otter * 3):
        rows.append({"vessel": "otter", "twin": f"/srv/twins/{twin}", "detector": "oddit", "magnitude": 1.0,
                     "auroc": 0.5 + 0.01 * i})
    rows += [{"vessel": "remus100", "twin": "/srv/twins/remus100-waypoint-quick", "detector": "oddit",
              "magnitude": 1.0, "auroc": 0.9}]
    return pd.DataFrame(rows)


def test_the_current_variants_of_a_twin_are_not_pooled():
    fig = metric_boxplot(_runs(["otter-waypoint-quick", "otter-waypoint-unobserved-quick"]))
    names = sorted(t.name for t in fig.data)
    assert names == ["otter · otter-waypoint-quick", "otter · otter-waypoint-unobserved-quick",
                     "remus100 · remus100-waypoint-quick"]
    assert sorted(len(t.y) for t in fig.data) == [1, 3, 3]          # three missions each, never six in one box


def test_one_twin_per_vessel_is_coloured_by_vessel():
    fig = metric_boxplot(_runs(["otter-waypoint-quick"]))
    assert sorted(t.name for t in fig.data) == ["otter", "remus100"]


def test_the_tradeoff_is_drawn_as_sorted_points():
    """Rates that are not monotone in the threshold (an episode split in two) are joined by rate, so the
    line never crosses itself; the chosen threshold keeps its own point."""
    from oddit.eval.plots import tradeoff_figure

    curve = pd.DataFrame({"threshold": [0.1, 0.2, 0.3, 0.4], "false_alarms_per_hour": [3.0, 1.0, 2.0, 0.0],
                          "median_delay_s": [1.0, 4.0, 3.0, 9.0], "recall": [1.0, 1.0, 1.0, 0.5]})
    fig = tradeoff_figure(curve, threshold=0.3)
    assert list(fig.data[0].x) == [0.0, 1.0, 2.0, 3.0] and list(fig.data[0].y) == [9.0, 4.0, 3.0, 1.0]
    assert [c[0] for c in fig.data[0].customdata] == [0.4, 0.2, 0.3, 0.1]
    assert (fig.data[1].x[0], fig.data[1].y[0]) == (2.0, 3.0)
