"""Paper-style tables from a stored experiment, with the paper's values beside ours.

Every table names its detector (in its title, and a ``detector`` column in each cell: with
``recommended``, each twin's own), the future-controls mode and the threshold rule (the calibrated
rule first, the paper's beside it); detection rate, delay, false alarms per hour, lead over the
reactive baseline and lead before OOD arrival (which the paper lacks) are columns of every main
table.  Leads are medians with their n (the events that have one), and the lead before arrival also
as lead - (arrival - onset), what an alarm gains over one at the onset itself.  False alarms per
hour are counted over the *distinct* clean missions of a cell (RQ1's seven sigma copies of one path
share one clean copy: its hours count once), with those hours stated.  AUROC and TNR@TPR95 are
threshold-free, so the statistics on them (Spearman, Kruskal-Wallis) are computed once.  Each cell's
mean AUROC comes with a 95 % bootstrap interval over its missions (``BOOTSTRAP`` resamples, seeded),
and every title names the world the missions were simulated in (``oddit.sim.instruments``).
"""
from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..detect.registry import PAPER
from . import paper_values as P
from . import stats as S
from .store import Store

__all__ = ["run_table", "runs_of", "distinct_clean_missions", "distinct_false_alarms", "report_tables", "render",
           "bootstrap_interval", "rate_interval"]

MEAN_METRICS = ("auroc", "tnr_at_tpr95", "detected", "delay", "left_envelope", "warned_before_arrival")
MEDIAN_METRICS = ("lead", "lead_before_arrival", "lead_beyond_onset_alarm")     # given as median with n
PERCENT = ("auroc", "tnr_at_tpr95", "detected", "left_envelope", "warned_before_arrival")
_ODDIT, _DTM_R, _DTM_E, _REACTIVE = PAPER
METHOD_PAIRS = ((_ODDIT, _DTM_R), (_ODDIT, _DTM_E), (_DTM_R, _DTM_E), (_ODDIT, _REACTIVE))     # the paper's RQ4
BOOTSTRAP = 2000           # resamples of a cell's missions for its AUROC interval


def bootstrap_interval(values, level: float = 0.95, n: int = BOOTSTRAP, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` (NaN dropped; NaNs for fewer than 2)."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) < 2:
        return math.nan, math.nan
    means = np.random.default_rng(seed).choice(x, size=(n, len(x)), replace=True).mean(axis=1)
    lo, hi = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def rate_interval(counts, hours, level: float = 0.95, n: int = BOOTSTRAP, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of a rate (sum of ``counts`` / sum of ``hours``, one pair per mission)
    with the missions resampled: false alarms cluster by mission, so the mission is the unit that is drawn
    (NaNs for fewer than 2 missions or no hours)."""
    c, h = np.asarray(counts, dtype=float), np.asarray(hours, dtype=float)
    ok = np.isfinite(c) & np.isfinite(h)
    c, h = c[ok], h[ok]
    if len(c) < 2 or h.sum() <= 0:
        return math.nan, math.nan
    idx = np.random.default_rng(seed).integers(0, len(c), size=(n, len(c)))
    rates = c[idx].sum(axis=1) / np.maximum(h[idx].sum(axis=1), 1e-12)
    lo, hi = np.quantile(rates, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def run_table(store: Store, experiment_id: int | None) -> pd.DataFrame:
    """One row per run: grouping columns, zigzag delta [deg] and every metric (wide).
    ``experiment_id=None``: the runs saved from the live page (no experiment)."""
    if experiment_id is None:
        runs = store.runs()
        runs = runs[runs["experiment_id"].isna()].reset_index(drop=True)
        metrics = store.metrics(run_ids=runs["run_id"].tolist())
    else:
        runs = store.runs(experiment_id=experiment_id)
        metrics = store.metrics(experiment_id=experiment_id)
    if runs.empty:
        return runs
    m = metrics.pivot_table(index="run_id", columns="name", values="value", aggfunc="first", dropna=False)
    runs = runs.join(m, on="run_id")
    runs["delta_deg"] = [round(math.degrees(json.loads(s).get("zigzag_delta", 0.0))) for s in runs["scenario"]]
    ev = store.events(runs["run_id"].tolist())
    onset = ev.groupby("run_id")["onset"].first() if not ev.empty else pd.Series(dtype=float)
    runs["onset"] = runs["run_id"].map(onset)
    runs["saved"] = runs["finished"]
    runs["twin"] = [Path(str(t)).name for t in runs["twin"]]      # the twin's name, never a server path
    runs["clean_mission"] = [_clean_key(s) for s in runs["scenario"]]
    return runs


def _clean_key(scenario: str) -> str:
    """The mission a run's clean copy flies: its scenario without the disturbance and the seed."""
    d = json.loads(scenario)
    return json.dumps({k: v for k, v in d.items() if k not in ("disturbance", "seed")}, sort_keys=True)


def runs_of(runs: pd.DataFrame, detector: str) -> tuple[pd.DataFrame, str]:
    """The runs of ``detector`` (``recommended``: each twin's recommended detector's, or the paper's ODDIT's
    where no run is marked recommended) and their name in words."""
    from ..detect.registry import ODDIT, RECOMMENDED, canonical

    if detector == RECOMMENDED:
        rec = runs["recommended"] == 1.0 if "recommended" in runs else pd.Series(False, index=runs.index)
        if not rec.any():          # runs stored before the recommendation, or without it: the paper's ODDIT
            return runs[runs["detector"] == ODDIT], f"{ODDIT} (no run here is of a recommended detector)"
        names = ", ".join(sorted(runs.loc[rec, "detector"].unique()))
        return runs[rec], f"each twin's recommended detector ({names})"
    name = canonical(detector)
    return runs[runs["detector"] == name], name


def _paper(table: dict, key, metric: str):
    cell = table.get(key)
    return np.nan if not cell or metric not in cell else cell[metric]


def distinct_clean_missions(g: pd.DataFrame) -> pd.DataFrame:
    """One run per distinct clean mission of a cell's runs (each twin's clean copy counted once)."""
    return g.drop_duplicates(["twin", "clean_mission"])


def distinct_false_alarms(g: pd.DataFrame) -> pd.Series:
    """False alarms per hour over a cell's distinct clean missions, and those hours."""
    if not {"false_alarms_clean", "clean_hours"} <= set(g.columns) or g["clean_hours"].isna().all():
        return pd.Series({"false_alarms_per_hour": g["false_alarms_per_hour"].mean(), "clean_hours": math.nan})
    once = distinct_clean_missions(g)
    hours = float(once["clean_hours"].sum())
    return pd.Series({"false_alarms_per_hour": float(once["false_alarms_clean"].sum()) / hours if hours else math.nan,
                      "clean_hours": hours})


def _main(df: pd.DataFrame, by: list[str], paper: dict | None, key) -> pd.DataFrame:
    g = df.groupby(by, dropna=False, observed=True)
    out = g[[c for c in MEAN_METRICS if c in df]].mean()
    for c in PERCENT:
        if c in out:
            out[c] *= 100
    fa = g.apply(distinct_false_alarms, include_groups=False)
    out.insert(out.columns.get_loc("delay") + 1 if "delay" in out else len(out.columns), "false_alarms_per_hour",
               fa["false_alarms_per_hour"])
    out.insert(out.columns.get_loc("false_alarms_per_hour") + 1, "clean_hours", fa["clean_hours"])
    for c in MEDIAN_METRICS:
        if c in df:
            out[f"{c}_median"], out[f"{c}_n"] = g[c].median(), g[c].count()
    if "auroc" in out:
        ci = g["auroc"].agg(lambda a: bootstrap_interval(a))
        at = out.columns.get_loc("auroc") + 1
        out.insert(at, "auroc_ci95_hi", [100 * c[1] for c in ci])
        out.insert(at, "auroc_ci95_lo", [100 * c[0] for c in ci])
    out.insert(0, "missions", g.size())
    if "detector" in df and "detector" not in by:
        out.insert(0, "detector", g["detector"].agg(lambda d: ", ".join(sorted(set(d)))))
    if paper is not None:
        idx = out.index
        out.insert(out.columns.get_loc("auroc") + 1, "paper_auroc", [_paper(paper, key(i), "auroc") for i in idx])
        out.insert(out.columns.get_loc("tnr_at_tpr95") + 1, "paper_tnr_at_tpr95",
                   [_paper(paper, key(i), "tnr_at_tpr95") for i in idx])
    return out.reset_index()


def _spearman(df: pd.DataFrame, x: str) -> pd.DataFrame:
    rows = []
    for (vessel, mode), g in df.groupby(["vessel", "mode"]):
        for metric in ("auroc", "tnr_at_tpr95"):
            d = g[[x, metric]].dropna()
            if d[x].nunique() > 1 and len(d) > 2:
                r, p = S.spearman(d[x], d[metric])
                strength = "negligible" if abs(r) < 0.1 else "weak" if abs(r) < 0.4 else \
                    "moderate" if abs(r) < 0.7 else "strong"
                rows.append({"vessel": vessel, "mode": mode, "metric": metric, "r_s": r, "p": p,
                             "significant": p < S.ALPHA, "strength": strength})
    return pd.DataFrame(rows)


def _pairs_between(df: pd.DataFrame, group: str, within: list[str]) -> pd.DataFrame:
    """Kruskal-Wallis across ``group`` values, Dunn-Bonferroni and A12 per pair (appendix tables)."""
    rows = []
    for keys, g in df.groupby(within):
        for metric in ("auroc", "tnr_at_tpr95"):
            groups = {str(k): v[metric].dropna().to_numpy() for k, v in g.groupby(group)}
            groups = {k: v for k, v in groups.items() if v.size}
            if len(groups) < 2:
                continue
            try:
                _, p_kw = S.kruskal_wallis(groups)
            except ValueError:
                p_kw = math.nan
            dunn = S.dunn_bonferroni(groups).set_index(["a", "b"])["p_adj"]
            for a, b in itertools.combinations(groups, 2):
                a12 = S.vargha_delaney_a12(groups[a], groups[b])
                rows.append({**dict(zip(within, keys if isinstance(keys, tuple) else (keys,))), "metric": metric,
                             "a": a, "b": b, "kruskal_p": p_kw, "dunn_p_bonferroni": dunn[(a, b)], "a12": a12,
                             "magnitude": S.a12_magnitude(a12),
                             "comparison": "better" if a12 > 0.5 else "worse" if a12 < 0.5 else "equal"})
    return pd.DataFrame(rows)


def _rq4(df: pd.DataFrame) -> pd.DataFrame:
    """Pairs of methods per disturbance, vessel and mode: the paper's chi-square on the pooled per-second
    decisions with Cohen's h, and beside it a paired Wilcoxon test on the per-mission accuracy (the
    seconds of one mission are autocorrelated, so the mission is the observation) with Vargha-Delaney
    A12. A verdict says better/worse only when its test is significant and its effect is not negligible."""
    rows = []
    if not {"n_correct", "n_rows"} <= set(df.columns):      # runs stored without decision counts
        return pd.DataFrame(rows)
    df = df.assign(**{c: df[c] if c in df else default for c, default in (("rule", "paper"), ("current", "observed"))})
    for (dist, vessel, mode, rule, current), g in df.groupby(["disturbance", "vessel", "mode", "rule", "current"],
                                                             observed=True):
        acc = g.groupby("detector")[["n_correct", "n_rows"]].sum()
        per_mission = (g.assign(accuracy=g["n_correct"] / g["n_rows"])
                       .pivot_table(index="mission", columns="detector", values="accuracy", aggfunc="first"))
        for a, b in METHOD_PAIRS:
            if a not in acc.index or b not in acc.index:
                continue
            ca, na = acc.loc[a]
            cb, nb = acc.loc[b]
            chi2, p = S.chi_square_decisions(int(ca), int(na), int(cb), int(nb))
            h = S.cohens_h(ca / na, cb / nb)
            pair = per_mission[[a, b]].dropna()
            w, p_w = S.wilcoxon_paired(pair[a], pair[b]) if len(pair) else (math.nan, math.nan)
            a12 = S.vargha_delaney_a12(pair[a], pair[b]) if len(pair) else math.nan
            a12_mag = S.a12_magnitude(a12) if len(pair) else "n/a"
            pv = P.rq4_lookup(dist, vessel, a, b)
            rows.append({"disturbance": dist, "vessel": vessel, "mode": mode, "rule": rule, "current": current,
                         "a": a, "b": b,
                         "accuracy_a": 100 * ca / na, "accuracy_b": 100 * cb / nb, "chi2": chi2, "p": p,
                         "cohens_h": h, "magnitude": S.h_magnitude(h),
                         "comparison": S.verdict(p, S.h_magnitude(h), h),
                         "missions": len(pair), "wilcoxon_p": p_w, "a12": a12, "a12_magnitude": a12_mag,
                         "per_mission": S.verdict(p_w, a12_mag, a12 - 0.5) if len(pair) else "n/a",
                         "paper": "" if not pv else f"{pv['comparison']}, p {pv['chi2_p']}, h {pv['cohens_h']} "
                                                    f"({pv['magnitude']})"})
    return pd.DataFrame(rows)


def report_tables(store: Store, experiment_id: int, detector: str = "recommended") -> dict[str, pd.DataFrame]:
    """The paper's tables of ``detector`` (``recommended``: each twin's own, ``oddit.detect.registry``) for
    whatever RQs the experiment holds (empty ones are left out); each title and table names the detector."""
    runs = run_table(store, experiment_id)
    if runs.empty:
        return {}
    runs["rule"] = pd.Categorical(runs["rule"], [r for r in ("calibrated", "paper") if r in set(runs["rule"])]
                                  + sorted(set(runs["rule"]) - {"calibrated", "paper"}))
    own, who = runs_of(runs, detector)
    worlds = sorted(set(runs["world"])) if "world" in runs else ["paper"]
    who = f"{who}, {' and '.join(worlds)} world"
    sigma = "sigma [m]" if worlds == ["paper"] else "sigma [m] (paper world) or x nominal (realistic)"
    once = own[own.rule == own.rule.cat.categories[0]]     # threshold-free statistics: one rule's runs
    t: dict[str, pd.DataFrame] = {}

    def named(df: pd.DataFrame) -> pd.DataFrame:
        return df if df.empty or "detector" in df else df.assign(detector=who)[["detector", *df.columns]]

    sensor, sensor1 = own[own.disturbance == "sensor"], once[once.disturbance == "sensor"]
    if len(sensor):
        t[f"RQ1 sensor noise, {who} (vessel x {sigma})"] = _main(sensor, ["mode", "rule", "vessel", "magnitude"],
                                                                   P.RQ1_SENSOR, lambda i: (i[2], int(round(i[3]))))
        t[f"RQ1 Spearman (magnitude vs metric), {who}"] = named(_spearman(sensor1, "magnitude"))
        t[f"RQ1 appendix: vessels compared, {who}"] = named(_pairs_between(sensor1, "vessel", ["mode"]))
        t[f"RQ1 appendix: magnitudes compared, {who}"] = named(_pairs_between(sensor1, "magnitude", ["mode", "vessel"]))
    act, act1 = own[own.disturbance == "actuator"], once[once.disturbance == "actuator"]
    if len(act):
        t[f"RQ2 actuator fault, {who} (vessel x normal delta [deg])"] = _main(
            act, ["mode", "rule", "vessel", "delta_deg"], P.RQ2_NORMAL_ANGLE, lambda i: (i[2], int(i[3])))
        t[f"RQ2 actuator fault, {who} (vessel x extreme angle [deg])"] = _main(
            act, ["mode", "rule", "vessel", "magnitude"], P.RQ2_EXTREME_ANGLE, lambda i: (i[2], int(round(i[3]))))
        t[f"RQ2 Spearman (extreme angle vs metric), {who}"] = named(_spearman(act1, "magnitude"))
        t[f"RQ2 appendix: vessels compared per extreme angle, {who}"] = named(
            _pairs_between(act1, "vessel", ["mode", "magnitude"]))
    cur, cur1 = own[own.disturbance == "current"], once[once.disturbance == "current"]
    if len(cur):
        t[f"RQ3 ocean current, {who} (vessel; current observed = Vc a twin input, unobserved = not)"] = _main(
            cur, ["mode", "rule", "current", "vessel"], P.RQ3_CURRENT, lambda i: i[3])
        t[f"RQ3 appendix: vessels compared, {who}"] = named(_pairs_between(cur1, "vessel", ["mode", "current"]))
    if runs.detector.nunique() > 1:
        t[f"RQ4 methods compared (pooled chi-square with Cohen's h; per-mission Wilcoxon with A12), "
          f"{' and '.join(worlds)} world"] = _rq4(runs)
        t[f"Detectors side by side, {' and '.join(worlds)} world"] = _main(runs, ["mode", "rule", "disturbance", "current", "vessel", "detector"],
                                            None, None)
    return {k: v for k, v in t.items() if v is not None and len(v)}


def _md(df: pd.DataFrame) -> str:
    def fmt(v):
        if isinstance(v, float):
            return "" if math.isnan(v) else f"{v:.4g}"
        return str(v)
    head = "| " + " | ".join(map(str, df.columns)) + " |"
    sep = "|" + "---|" * len(df.columns)
    body = ["| " + " | ".join(fmt(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, sep, *body])


def render(tables: dict[str, pd.DataFrame], fmt: str = "md") -> str:
    """Tables as one Markdown, CSV (sections separated by a '# title' line) or LaTeX document."""
    parts = []
    for title, df in tables.items():
        if fmt == "md":
            parts.append(f"## {title}\n\n{_md(df)}\n")
        elif fmt == "csv":
            parts.append(f"# {title}\n{df.to_csv(index=False)}")
        else:
            parts.append(f"% {title}\n" + df.to_latex(index=False, float_format="%.4g", na_rep="",
                                                       caption=title.replace("_", " ")))
    return "\n".join(parts)
