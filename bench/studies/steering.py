"""The steering check on validation missions: what it sees of a stuck rudder, and where AUROC is lost.

    python -m bench.studies.steering [--twins NAME ...] [--workers 2] [--out bench/results/steering.json]

For the shipped zigzag twins the steering check runs for (Mariner, container, Remus 100; quick and
standard), causal mode, on the twin's plan only (training and validation missions; the test missions
are never read):
- the steering residual |logged rudder - a healthy steering gear's|
  (``oddit.detect.checks.steering_residuals``) on the normal training and validation missions (its
  worst, in degrees), and on the validation rudder faults: the share of fault samples above the
  1 deg tolerance and the residual one second after the onset;
- per scorer (ODDIT, oddit-norm, their "+steer" and "+hold" forms: ``SCORED``, the candidates of
  those two bases without the position check), fitted on the training
  missions: the validation AUROC per fault mission, as the report's RQ2 cells average it (the
  mission's fault samples against its own normal ones), by zigzag angle, and the share of the lost
  AUROC that is the onset sample's (the one sample no causal check can see: the fault acts from
  it, the logged rudder has not moved yet) and that of the 30 s after the fault ends (normal by
  the label, while the rudder comes back from the stuck angle at the servo's rate).
Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse

import numpy as np

from bench.common import RESULTS, run_all
from oddit.detect import registry as R

TWINS = ("mariner-zigzag-quick", "mariner-zigzag-standard", "container-zigzag-quick", "container-zigzag-standard",
         "remus100-zigzag-quick", "remus100-zigzag-standard")
STEER = next(c for c, s in R.CHECKS.items() if R.scorer_class(s).needs_plan)     # the steering check's part
# ODDIT and oddit-norm (the candidates' held bases), alone, "+steer", "+hold", "+steer+hold", in candidate order
_HELD = {R.parse(n).base for n in R.CANDIDATES if R.parse(n).hold}
SCORED = tuple(n for n in R.CANDIDATES if R.parse(n).base in _HELD and set(R.parse(n).checks) <= {STEER})
AFTER_S = 30.0           # [s] after the fault's end, counted apart


def _losses(s: np.ndarray, y: np.ndarray, onset: np.ndarray, after: np.ndarray) -> tuple[float, float, float]:
    """One mission: 1 - AUROC, and the parts of it from the onset sample and from the negatives
    ``after`` the fault (a misordered pair counts 1, a tie 1/2, over all positive x negative pairs)."""
    pos, neg = s[y == 1], s[y == 0]
    pair = (neg[None, :] > pos[:, None]) + 0.5 * (neg[None, :] == pos[:, None])     # (P, N)
    total = pair.sum() / pair.size
    first = pair[onset[y == 1]].sum() / pair.size
    late = pair[~onset[y == 1]][:, after[y == 0]].sum() / pair.size
    return float(total), float(first), float(late)


def run_one(name: str) -> dict:
    from oddit.detect.checks import STEERING_TOLERANCE, steering_residuals
    from oddit.detect.detector import make_detector
    from oddit.sim.scenario import make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.inference import set_num_threads
    from oddit.twin.installed import twins_dir

    set_num_threads(1)
    twin = DigitalTwin.load(twins_dir() / name)
    plan = make_plan("rq2", twin.vessel, seed=0)
    faults = plan.validation_disturbed
    train, normal, disturbed = simulate(plan.train), simulate(plan.validation_normal), simulate(faults)

    def residuals(data, scenarios):
        return {m: steering_residuals(g.sort_values("t"), scenarios[m].plan) for m, g in data.groupby("mission")}

    normal_worst = max(d.max() for part in (residuals(train, plan.train), residuals(normal, plan.validation_normal))
                       for d in part.values())
    on_fault, first_s = [], []
    for m, d in residuals(disturbed, faults).items():
        g = disturbed[disturbed.mission == m].sort_values("t")
        t, on = g["t"].to_numpy(), faults[m].onset()
        on_fault.append(d[(t > on) & (g["ood"].to_numpy() == 1)])
        first_s.append(d[np.searchsorted(t, on) + 1])
    out = {"twin": name, "mode": "causal", "normal_worst_deg": round(float(np.degrees(normal_worst)), 4),
           "fault_samples_above_tolerance": round(float((np.concatenate(on_fault) > STEERING_TOLERANCE).mean()), 4),
           "one_second_after_onset_deg": [round(float(np.degrees(x)), 3) for x in first_s], "scorers": {}}

    f_train = twin.forecasts(train, "causal", plan.train)
    f_dist = twin.forecasts(disturbed, "causal", faults)
    for name_d in SCORED:
        det = make_detector(name_d, twin, "causal").fit(train, f_train)
        rd = det.scorer.score(disturbed, f_dist)
        by_delta: dict[str, list] = {}
        for m, g in rd.groupby("mission"):
            sc = faults[m]
            on, end = sc.onset(), sc.onset() + sc.disturbance.duration
            t, y = g["t"].to_numpy(), g["ood"].to_numpy().astype(int)
            loss = _losses(g["score"].to_numpy(), y, t == on, (t >= end) & (t < end + AFTER_S))
            by_delta.setdefault(f"{np.degrees(sc.zigzag_delta):.0f}", []).append(loss)
        out["scorers"][name_d] = {
            delta: {"missions": len(v), "auroc": round(1 - float(np.mean([x[0] for x in v])), 5),
                    "lost_onset_sample": round(float(np.mean([x[1] for x in v])), 5),
                    "lost_after_the_fault": round(float(np.mean([x[2] for x in v])), 5)}
            for delta, v in sorted(by_delta.items(), key=lambda kv: float(kv[0]))}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS), choices=list(TWINS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(RESULTS / "steering.json"))
    a = ap.parse_args(argv)

    run_all(run_one, a.twins, a.workers, a.out, {"mode": "causal", "split": "validation (the test missions unseen)"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
