"""Plotly figures from result tables (no Streamlit here)."""
from __future__ import annotations

import pandas as pd
import plotly.express as px
import plotly.graph_objects as go

__all__ = ["metric_boxplot"]


def metric_boxplot(runs: pd.DataFrame, metric: str = "auroc", x: str = "magnitude",
                   color: str = "vessel", title: str | None = None) -> go.Figure:
    """Boxplots of a per-mission metric (one observation = one test mission), like the paper's figures."""
    df = runs.dropna(subset=[metric]).copy()
    if metric in ("auroc", "tnr_at_tpr95"):
        df[metric] = 100 * df[metric]
    fig = px.box(df, x=x, y=metric, color=color, points="all",
                 title=title or f"{metric} per test mission", labels={metric: metric + (" [%]" if metric in
                                                                                       ("auroc", "tnr_at_tpr95") else "")})
    fig.update_layout(boxmode="group", height=450)
    return fig
