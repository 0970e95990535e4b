"""Reference values transcribed from the ODDIT paper (arXiv 2504.19816).

Source: ``/work/shared/reference/paper.tex``. Every number below is copied from
a result table of that LaTeX file; the table label is given in a comment above
each variable. Nothing here is computed, except ``RQ2_SPEARMAN_SIGNED`` (sign
taken from a printed marker, see there) and the tiny accessor ``rq4_lookup``.

Conventions
-----------
* Vessel keys: "mariner", "container", "remus100" (Remus 100), "npsauv"
  (NPS AUV), "otter".
* Metric keys: "auroc", "tnr_at_tpr95".
* AUROC / TNR@TPR95 are in PERCENT as printed. Cells written
  ``\\newPerc{96.03}`` or ``96.03\\%`` are copied verbatim; cells written
  ``\\perc{0.9163}`` are rendered by the paper's macro as ``0.9163*100`` printed
  by pgfmathprintnumber (2 decimals, trailing zeros dropped, e.g.
  ``\\perc{0.9990}`` prints "99.9"), so they are stored as x*100 (91.63, 99.9).
  Floats drop trailing zeros too (97.00 -> 97.0).
* Spearman r_s, Cohen's h and Vargha-Delaney A12 are unitless, as printed.
* p-values are printed only as bounds; they are kept as the printed string
  (normalised to "< 0.05", "> 0.05", "< .001", "> .05"). The "significant" /
  "p_significant" flag is True where the cell carries the paper's star
  (p < 0.05). Note the paper calls a pairwise result significant only if it is
  starred AND its effect size is non-negligible; combine the two fields for that.
* Pairwise "comparison" is vessel_1 (or noise_1 / method_1) relative to
  vessel_2; "effect_size" decodes the superscript mark on the Comp. cell:
  bullet=negligible, triangledown=small, triangle=medium, diamond=large.

Label / naming mismatch: the paper's table labels lag its RQ numbering.
  paper RQ1 sensor noise     -> tab:rq1_sensor_noise_with_correlation -> RQ1_SENSOR*
  paper RQ2 actuator noise   -> tab:rq1_zigzag, tab:rq1_zigzag_correlation -> RQ2_*
  paper RQ3 ocean current    -> tab:rq2_ocean_current -> RQ3_CURRENT
  paper RQ4 method comparison-> tab:rq3_sensornoise / _actuatornoise / _oceancurrent -> RQ4
  appendix                   -> tab:rq1a_*, tab:rq1b_*, tab:rq1c_*, tab:rq2c_* -> RQ1A_/RQ1B_/RQ1C_/RQ2C_*

Coverage: sensor noise has no Container row (4 vessels); actuator noise has
Mariner, Container, Remus 100 only; ocean current has Remus 100, NPS AUV,
Otter only. m2..m8 are keyed as ints 2..8 (the paper's noise magnitude labels;
the paper does not tie them to a numeric sigma in these tables).

Oddities kept exactly as printed (not "fixed"):
* tab:rq1_zigzag_correlation prints r_s without sign; Mariner AUROC, Remus 100
  AUROC and Remus 100 TNR@TPR95 carry a \\neg superscript on Strength, which the
  text reads as negative (-0.09, -0.65, -0.58). Mariner/Container TNR and
  Container AUROC have no marker (text: 0.27, 0.33, 0.27).
* tab:rq3_actuatornoise: Remus 100 DTM-R vs DTM-E has h = 1.35 labelled
  "Medium" (Cohen's usual threshold would call it large).
* tab:rq3_oceancurrent: NPS AUV DTM-R vs DTM-E is "Worse", while the text says
  DTM-R outperforms DTM-E "in all cases".
* tab:rq3_sensornoise: NPS AUV ODDIT vs DTM-R p printed "<.001" (no space).
* tab:rq2c_ood_comparison only tabulates the 40 deg rudder angle.
"""
from ..detect.registry import PAPER

ODDIT, DTM_R, DTM_E, _ = PAPER          # the paper's methods by the registry's names

# ---------------------------------------------------------------- RQ1 sensor noise

# tab:rq1_sensor_noise_with_correlation -- key (vessel, m) with m = 2..8; percent.
RQ1_SENSOR = {
    ('mariner', 2): {'auroc': 96.03, 'tnr_at_tpr95': 87.91},
    ('mariner', 3): {'auroc': 94.34, 'tnr_at_tpr95': 83.36},
    ('mariner', 4): {'auroc': 96.23, 'tnr_at_tpr95': 89.96},
    ('mariner', 5): {'auroc': 97.19, 'tnr_at_tpr95': 90.13},
    ('mariner', 6): {'auroc': 97.0, 'tnr_at_tpr95': 91.96},
    ('mariner', 7): {'auroc': 96.76, 'tnr_at_tpr95': 91.97},
    ('mariner', 8): {'auroc': 95.79, 'tnr_at_tpr95': 86.76},
    ('remus100', 2): {'auroc': 98.58, 'tnr_at_tpr95': 96.82},
    ('remus100', 3): {'auroc': 99.23, 'tnr_at_tpr95': 98.27},
    ('remus100', 4): {'auroc': 99.37, 'tnr_at_tpr95': 98.71},
    ('remus100', 5): {'auroc': 99.37, 'tnr_at_tpr95': 98.64},
    ('remus100', 6): {'auroc': 99.48, 'tnr_at_tpr95': 98.78},
    ('remus100', 7): {'auroc': 99.64, 'tnr_at_tpr95': 99.07},
    ('remus100', 8): {'auroc': 99.53, 'tnr_at_tpr95': 99.26},
    ('npsauv', 2): {'auroc': 97.47, 'tnr_at_tpr95': 93.8},
    ('npsauv', 3): {'auroc': 98.35, 'tnr_at_tpr95': 95.99},
    ('npsauv', 4): {'auroc': 98.72, 'tnr_at_tpr95': 97.32},
    ('npsauv', 5): {'auroc': 98.98, 'tnr_at_tpr95': 97.71},
    ('npsauv', 6): {'auroc': 99.18, 'tnr_at_tpr95': 98.26},
    ('npsauv', 7): {'auroc': 99.34, 'tnr_at_tpr95': 98.2},
    ('npsauv', 8): {'auroc': 99.48, 'tnr_at_tpr95': 98.56},
    ('otter', 2): {'auroc': 97.98, 'tnr_at_tpr95': 95.8},
    ('otter', 3): {'auroc': 98.52, 'tnr_at_tpr95': 96.81},
    ('otter', 4): {'auroc': 98.94, 'tnr_at_tpr95': 97.39},
    ('otter', 5): {'auroc': 98.98, 'tnr_at_tpr95': 97.43},
    ('otter', 6): {'auroc': 99.06, 'tnr_at_tpr95': 97.71},
    ('otter', 7): {'auroc': 99.23, 'tnr_at_tpr95': 98.01},
    ('otter', 8): {'auroc': 99.33, 'tnr_at_tpr95': 98.08},
}



# tab:rq1_sensor_noise_with_correlation, Correlation columns -- (r_s, p<0.05 starred).
RQ1_SENSOR_SPEARMAN = {
    'mariner': {'auroc': (0.02, False), 'tnr_at_tpr95': (0.01, False)},
    'remus100': {'auroc': (0.33, True), 'tnr_at_tpr95': (0.32, True)},
    'npsauv': {'auroc': (0.68, True), 'tnr_at_tpr95': (0.7, True)},
    'otter': {'auroc': (0.61, True), 'tnr_at_tpr95': (0.6, True)},
}



# tab:rq1_sensor_noise_with_correlation, Correlation columns, full cells (p as printed).
RQ1_SENSOR_SPEARMAN_DETAIL = {
    'mariner': {'auroc': {'r_s': 0.02, 'p': '> 0.05', 'significant': False, 'strength': 'Very weak'}, 'tnr_at_tpr95': {'r_s': 0.01, 'p': '> 0.05', 'significant': False, 'strength': 'Very weak'}},
    'remus100': {'auroc': {'r_s': 0.33, 'p': '< 0.05', 'significant': True, 'strength': 'Weak'}, 'tnr_at_tpr95': {'r_s': 0.32, 'p': '< 0.05', 'significant': True, 'strength': 'Weak'}},
    'npsauv': {'auroc': {'r_s': 0.68, 'p': '< 0.05', 'significant': True, 'strength': 'Strong'}, 'tnr_at_tpr95': {'r_s': 0.7, 'p': '< 0.05', 'significant': True, 'strength': 'Strong'}},
    'otter': {'auroc': {'r_s': 0.61, 'p': '< 0.05', 'significant': True, 'strength': 'Strong'}, 'tnr_at_tpr95': {'r_s': 0.6, 'p': '< 0.05', 'significant': True, 'strength': 'Strong'}},
}


# tab:oddit-vessel-ranking -- RQ1 vessel ranking per noise magnitude (best first;
# each rank is a tuple of tied vessels; empty ranks omitted).
RQ1_VESSEL_RANKING = {
    "auroc": {
        2: (("remus100",), ("npsauv", "otter"), ("mariner",)),
        3: (("remus100", "otter"), ("npsauv",), ("mariner",)),
        4: (("remus100", "npsauv", "otter"), ("mariner",)),
        5: (("remus100", "npsauv", "otter"), ("mariner",)),
        6: (("remus100",), ("npsauv", "otter"), ("mariner",)),
        7: (("remus100", "npsauv", "otter"), ("mariner",)),
        8: (("remus100", "npsauv", "otter"), ("mariner",)),
    },
    "tnr_at_tpr95": {
        2: (("remus100",), ("npsauv", "otter"), ("mariner",)),
        3: (("remus100", "otter"), ("npsauv",), ("mariner",)),
        4: (("remus100", "npsauv", "otter"), ("mariner",)),
        5: (("remus100", "npsauv"), ("otter",), ("mariner",)),
        6: (("remus100", "npsauv"), ("otter",), ("mariner",)),
        7: (("remus100", "npsauv", "otter"), ("mariner",)),
        8: (("remus100", "npsauv", "otter"), ("mariner",)),
    },
}

# Not a table: RQ1 results text, "a) Vessel Types" -- overall ranking, both metrics.
RQ1_VESSEL_RANKING_OVERALL = (("remus100",), ("npsauv", "otter"), ("mariner",))

# Not a table: RQ1 results text, "b) Noise Magnitude" -- noise-magnitude ranking
# (best first, tied magnitudes grouped). Mariner and Remus 100: no significant
# differences between magnitudes, so no ranking is given for them.
RQ1_NOISE_RANKING = {
    ("npsauv", "auroc"): ((8,), (6, 7), (4, 5), (3,), (2,)),
    ("npsauv", "tnr_at_tpr95"): ((6, 8), (5, 7), (4,), (3,), (2,)),
    ("otter", "auroc"): ((8,), (7,), (4, 5, 6), (3,), (2,)),
    ("otter", "tnr_at_tpr95"): ((8,), (7,), (4, 5, 6), (3,), (2,)),
}



# ---------------------------------------------------------------- RQ2 actuator noise

# tab:rq1_zigzag -- key (vessel, rudder angle deg in 10/15/20/30); percent.
RQ2_NORMAL_ANGLE = {
    ('mariner', 10): {'auroc': 98.38, 'tnr_at_tpr95': 91.63},
    ('mariner', 15): {'auroc': 99.72, 'tnr_at_tpr95': 98.78},
    ('mariner', 20): {'auroc': 97.91, 'tnr_at_tpr95': 88.42},
    ('mariner', 30): {'auroc': 91.17, 'tnr_at_tpr95': 64.73},
    ('container', 10): {'auroc': 94.38, 'tnr_at_tpr95': 84.24},
    ('container', 15): {'auroc': 93.67, 'tnr_at_tpr95': 78.66},
    ('container', 20): {'auroc': 95.55, 'tnr_at_tpr95': 89.2},
    ('container', 30): {'auroc': 92.19, 'tnr_at_tpr95': 68.44},
    ('remus100', 10): {'auroc': 94.16, 'tnr_at_tpr95': 71.17},
    ('remus100', 15): {'auroc': 97.58, 'tnr_at_tpr95': 88.8},
    ('remus100', 20): {'auroc': 99.01, 'tnr_at_tpr95': 98.16},
    ('remus100', 30): {'auroc': 98.14, 'tnr_at_tpr95': 93.34},
}



# tab:rq1_zigzag_correlation -- key (vessel, extreme rudder angle deg in 40/45/50); percent.
RQ2_EXTREME_ANGLE = {
    ('mariner', 40): {'auroc': 97.92, 'tnr_at_tpr95': 86.92},
    ('mariner', 45): {'auroc': 97.79, 'tnr_at_tpr95': 95.28},
    ('mariner', 50): {'auroc': 94.67, 'tnr_at_tpr95': 75.46},
    ('container', 40): {'auroc': 93.32, 'tnr_at_tpr95': 76.63},
    ('container', 45): {'auroc': 91.88, 'tnr_at_tpr95': 74.6},
    ('container', 50): {'auroc': 96.64, 'tnr_at_tpr95': 89.18},
    ('remus100', 40): {'auroc': 99.23, 'tnr_at_tpr95': 96.96},
    ('remus100', 45): {'auroc': 98.56, 'tnr_at_tpr95': 94.82},
    ('remus100', 50): {'auroc': 92.45, 'tnr_at_tpr95': 64.65},
}



# tab:rq1_zigzag_correlation, Correlation columns -- (r_s AS PRINTED, i.e. unsigned, p<0.05 starred).
# See RQ2_SPEARMAN_DETAIL['neg_marker'] and RQ2_SPEARMAN_SIGNED for the sign.
RQ2_SPEARMAN = {
    'mariner': {'auroc': (0.09, False), 'tnr_at_tpr95': (0.27, False)},
    'container': {'auroc': (0.27, False), 'tnr_at_tpr95': (0.33, False)},
    'remus100': {'auroc': (0.65, True), 'tnr_at_tpr95': (0.58, False)},
}



# tab:rq1_zigzag_correlation, Correlation columns, full cells. neg_marker = Strength cell carries \textsuperscript{\neg}.
RQ2_SPEARMAN_DETAIL = {
    'mariner': {'auroc': {'r_s': 0.09, 'p': '> 0.05', 'significant': False, 'strength': 'Very weak', 'neg_marker': True}, 'tnr_at_tpr95': {'r_s': 0.27, 'p': '> 0.05', 'significant': False, 'strength': 'Weak', 'neg_marker': False}},
    'container': {'auroc': {'r_s': 0.27, 'p': '> 0.05', 'significant': False, 'strength': 'Weak', 'neg_marker': False}, 'tnr_at_tpr95': {'r_s': 0.33, 'p': '> 0.05', 'significant': False, 'strength': 'Weak', 'neg_marker': False}},
    'remus100': {'auroc': {'r_s': 0.65, 'p': '< 0.05', 'significant': True, 'strength': 'Strong', 'neg_marker': True}, 'tnr_at_tpr95': {'r_s': 0.58, 'p': '> 0.05', 'significant': False, 'strength': 'Moderate', 'neg_marker': True}},
}



# Derived (not printed): RQ2_SPEARMAN with the sign implied by the \neg marker; matches the RQ2 d) text
# ("-0.65", "-0.58" for Remus 100; "-0.09" for Mariner AUROC).
RQ2_SPEARMAN_SIGNED = {
    'mariner': {'auroc': (-0.09, False), 'tnr_at_tpr95': (0.27, False)},
    'container': {'auroc': (0.27, False), 'tnr_at_tpr95': (0.33, False)},
    'remus100': {'auroc': (-0.65, True), 'tnr_at_tpr95': (-0.58, False)},
}



# ---------------------------------------------------------------- RQ3 ocean current

# tab:rq2_ocean_current -- key vessel; percent.
RQ3_CURRENT = {
    'remus100': {'auroc': 99.91, 'tnr_at_tpr95': 99.72},
    'npsauv': {'auroc': 99.9, 'tnr_at_tpr95': 99.99},
    'otter': {'auroc': 99.98, 'tnr_at_tpr95': 99.95},
}



# ---------------------------------------------------------------- RQ4 method comparison

# tab:rq3_sensornoise (sensor), tab:rq3_actuatornoise (actuator), tab:rq3_oceancurrent (current)
# -- key (disturbance, vessel, method_1, method_2); comparison is method_1 relative to method_2.
RQ4 = {
    ('sensor', 'mariner', ODDIT, DTM_R): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.27, 'magnitude': 'Small'},
    ('sensor', 'mariner', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 1.52, 'magnitude': 'Large'},
    ('sensor', 'mariner', DTM_R, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.87, 'magnitude': 'Large'},
    ('sensor', 'remus100', ODDIT, DTM_R): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 1.83, 'magnitude': 'Large'},
    ('sensor', 'remus100', ODDIT, DTM_E): {'comparison': 'Worse', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.2, 'magnitude': 'Small'},
    ('sensor', 'remus100', DTM_R, DTM_E): {'comparison': 'Worse', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 2.04, 'magnitude': 'Large'},
    ('sensor', 'npsauv', ODDIT, DTM_R): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 1.61, 'magnitude': 'Large'},
    ('sensor', 'npsauv', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.98, 'magnitude': 'Large'},
    ('sensor', 'npsauv', DTM_R, DTM_E): {'comparison': 'Worse', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.63, 'magnitude': 'Medium'},
    ('sensor', 'otter', ODDIT, DTM_R): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 2.25, 'magnitude': 'Large'},
    ('sensor', 'otter', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.15, 'magnitude': 'Negligible'},
    ('sensor', 'otter', DTM_R, DTM_E): {'comparison': 'Worse', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 2.1, 'magnitude': 'Large'},
    ('actuator', 'mariner', ODDIT, DTM_R): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.2, 'magnitude': 'Small'},
    ('actuator', 'mariner', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 1.4, 'magnitude': 'Large'},
    ('actuator', 'mariner', DTM_R, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 1.2, 'magnitude': 'Large'},
    ('actuator', 'container', ODDIT, DTM_R): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.66, 'magnitude': 'Medium'},
    ('actuator', 'container', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 1.54, 'magnitude': 'Large'},
    ('actuator', 'container', DTM_R, DTM_E): {'comparison': 'Worse', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.87, 'magnitude': 'Large'},
    ('actuator', 'remus100', ODDIT, DTM_R): {'comparison': 'Worse', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.75, 'magnitude': 'Medium'},
    ('actuator', 'remus100', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.6, 'magnitude': 'Medium'},
    ('actuator', 'remus100', DTM_R, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 1.35, 'magnitude': 'Medium'},
    ('current', 'remus100', ODDIT, DTM_R): {'comparison': 'Equal', 'chi2_p': '> .05', 'chi2_p_op': '>', 'chi2_p_bound': 0.05, 'cohens_h': 0.11, 'magnitude': 'Negligible'},
    ('current', 'remus100', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.52, 'magnitude': 'Medium'},
    ('current', 'remus100', DTM_R, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.64, 'magnitude': 'Medium'},
    ('current', 'npsauv', ODDIT, DTM_R): {'comparison': 'Equal', 'chi2_p': '> .05', 'chi2_p_op': '>', 'chi2_p_bound': 0.05, 'cohens_h': 0.11, 'magnitude': 'Negligible'},
    ('current', 'npsauv', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.52, 'magnitude': 'Medium'},
    ('current', 'npsauv', DTM_R, DTM_E): {'comparison': 'Worse', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.64, 'magnitude': 'Medium'},
    ('current', 'otter', ODDIT, DTM_R): {'comparison': 'Equal', 'chi2_p': '> .05', 'chi2_p_op': '>', 'chi2_p_bound': 0.05, 'cohens_h': 0.11, 'magnitude': 'Negligible'},
    ('current', 'otter', ODDIT, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.35, 'magnitude': 'Small'},
    ('current', 'otter', DTM_R, DTM_E): {'comparison': 'Better', 'chi2_p': '< .001', 'chi2_p_op': '<', 'chi2_p_bound': 0.001, 'cohens_h': 0.46, 'magnitude': 'Small'},
}


RQ4_METHODS = (ODDIT, DTM_R, DTM_E)
RQ4_DISTURBANCES = ("sensor", "actuator", "current")

_FLIP = {"Better": "Worse", "Worse": "Better", "Equal": "Equal"}


def rq4_lookup(disturbance, vessel, method_a, method_b):
    """RQ4 row for (method_a vs method_b); if only the reverse order is
    tabulated, return a copy with "comparison" flipped. None if absent."""
    row = RQ4.get((disturbance, vessel, method_a, method_b))
    if row is not None:
        return row
    row = RQ4.get((disturbance, vessel, method_b, method_a))
    if row is None:
        return None
    return dict(row, comparison=_FLIP[row["comparison"]])



# ---------------------------------------------------------------- appendix (Dunn p, Vargha-Delaney A12)

# tab:rq1a_oddit_statistical_results -- key (vessel_1, vessel_2); all noise magnitudes pooled.
RQ1A_VESSEL_PAIRS = {
    ('mariner', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.057, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.043, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('mariner', 'npsauv'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.107, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.087, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('mariner', 'otter'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.086, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.064, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('remus100', 'npsauv'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.726, 'comparison': 'Better', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.778, 'comparison': 'Better', 'effect_size': 'large'}},
    ('remus100', 'otter'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.74, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.81, 'comparison': 'Better', 'effect_size': 'large'}},
    ('npsauv', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.503, 'comparison': 'Equal', 'effect_size': 'negligible'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.527, 'comparison': 'Equal', 'effect_size': 'negligible'}},
}



# tab:rq1b_noise_magnitude_comparison_npsauv / _otter -- key (vessel, m_1, m_2).
RQ1B_MAGNITUDE_PAIRS = {
    ('npsauv', 2, 3): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.24, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.23, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 2, 4): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.12, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.09, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 2, 5): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.06, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.05, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 2, 6): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.05, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.02, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 2, 7): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.02, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 2, 8): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.01, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 3, 4): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.34, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.26, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 3, 5): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.26, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.16, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 3, 6): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.18, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.08, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 3, 7): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.12, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.12, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 3, 8): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.07, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.04, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 4, 5): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.41, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.42, 'comparison': 'Worse', 'effect_size': 'small'}},
    ('npsauv', 4, 6): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.3, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.28, 'comparison': 'Worse', 'effect_size': 'medium'}},
    ('npsauv', 4, 7): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.21, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.27, 'comparison': 'Worse', 'effect_size': 'medium'}},
    ('npsauv', 4, 8): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.18, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.22, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 5, 6): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.37, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.32, 'comparison': 'Worse', 'effect_size': 'medium'}},
    ('npsauv', 5, 7): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.31, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.38, 'comparison': 'Worse', 'effect_size': 'small'}},
    ('npsauv', 5, 8): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.19, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.2, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('npsauv', 6, 7): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.41, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.54, 'comparison': 'Better', 'effect_size': 'negligible'}},
    ('npsauv', 6, 8): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.32, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.44, 'comparison': 'Worse', 'effect_size': 'negligible'}},
    ('npsauv', 7, 8): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.43, 'comparison': 'Worse', 'effect_size': 'negligible'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.34, 'comparison': 'Worse', 'effect_size': 'small'}},
    ('otter', 2, 3): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.29, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.32, 'comparison': 'Worse', 'effect_size': 'medium'}},
    ('otter', 2, 4): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.14, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.2, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 2, 5): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.13, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.2, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 2, 6): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.1, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.11, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 2, 7): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.06, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.07, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 2, 8): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.02, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.06, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 3, 4): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.29, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.36, 'comparison': 'Worse', 'effect_size': 'small'}},
    ('otter', 3, 5): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.28, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.33, 'comparison': 'Worse', 'effect_size': 'medium'}},
    ('otter', 3, 6): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.23, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.23, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 3, 7): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.15, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.15, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 3, 8): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.07, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.12, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 4, 5): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.39, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.48, 'comparison': 'Worse', 'effect_size': 'negligible'}},
    ('otter', 4, 6): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.38, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.36, 'comparison': 'Worse', 'effect_size': 'small'}},
    ('otter', 4, 7): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.31, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.26, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 4, 8): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.19, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.23, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 5, 6): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.51, 'comparison': 'Better', 'effect_size': 'negligible'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.39, 'comparison': 'Worse', 'effect_size': 'small'}},
    ('otter', 5, 7): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.4, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.27, 'comparison': 'Worse', 'effect_size': 'medium'}},
    ('otter', 5, 8): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.32, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.26, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 6, 7): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.41, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.35, 'comparison': 'Worse', 'effect_size': 'small'}},
    ('otter', 6, 8): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.29, 'comparison': 'Worse', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.21, 'comparison': 'Worse', 'effect_size': 'large'}},
    ('otter', 7, 8): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.42, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.35, 'comparison': 'Worse', 'effect_size': 'small'}},
}



# tab:rq1c_statistical_results -- key (m, vessel_1, vessel_2).
RQ1C_VESSEL_PAIRS_BY_MAGNITUDE = {
    (2, 'mariner', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.18, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.15, 'comparison': 'Worse', 'effect_size': 'large'}},
    (2, 'mariner', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.36, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.3, 'comparison': 'Worse', 'effect_size': 'small'}},
    (2, 'mariner', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.25, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.18, 'comparison': 'Worse', 'effect_size': 'large'}},
    (2, 'remus100', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.83, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.79, 'comparison': 'Better', 'effect_size': 'large'}},
    (2, 'remus100', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.76, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.69, 'comparison': 'Better', 'effect_size': 'small'}},
    (2, 'npsauv', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.35, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.28, 'comparison': 'Worse', 'effect_size': 'small'}},
    (3, 'mariner', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.03, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.04, 'comparison': 'Worse', 'effect_size': 'large'}},
    (3, 'mariner', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.09, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.14, 'comparison': 'Worse', 'effect_size': 'large'}},
    (3, 'mariner', 'otter'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.09, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.04, 'comparison': 'Worse', 'effect_size': 'large'}},
    (3, 'remus100', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.84, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.84, 'comparison': 'Better', 'effect_size': 'large'}},
    (3, 'remus100', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.81, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.81, 'comparison': 'Better', 'effect_size': 'large'}},
    (3, 'npsauv', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.44, 'comparison': 'Equal', 'effect_size': 'negligible'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.35, 'comparison': 'Worse', 'effect_size': 'small'}},
    (4, 'mariner', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.03, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.02, 'comparison': 'Worse', 'effect_size': 'large'}},
    (4, 'mariner', 'npsauv'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.07, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.02, 'comparison': 'Worse', 'effect_size': 'large'}},
    (4, 'mariner', 'otter'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.04, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.01, 'comparison': 'Worse', 'effect_size': 'large'}},
    (4, 'remus100', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.77, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.83, 'comparison': 'Better', 'effect_size': 'large'}},
    (4, 'remus100', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.74, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.88, 'comparison': 'Better', 'effect_size': 'large'}},
    (4, 'npsauv', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.42, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.47, 'comparison': 'Equal', 'effect_size': 'negligible'}},
    (5, 'mariner', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.04, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.02, 'comparison': 'Worse', 'effect_size': 'large'}},
    (5, 'mariner', 'npsauv'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.09, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.11, 'comparison': 'Worse', 'effect_size': 'large'}},
    (5, 'mariner', 'otter'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.08, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.13, 'comparison': 'Worse', 'effect_size': 'large'}},
    (5, 'remus100', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.69, 'comparison': 'Better', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.8, 'comparison': 'Better', 'effect_size': 'large'}},
    (5, 'remus100', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.73, 'comparison': 'Better', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.83, 'comparison': 'Better', 'effect_size': 'large'}},
    (5, 'npsauv', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.44, 'comparison': 'Equal', 'effect_size': 'negligible'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.61, 'comparison': 'Better', 'effect_size': 'small'}},
    (6, 'mariner', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.06, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.06, 'comparison': 'Worse', 'effect_size': 'large'}},
    (6, 'mariner', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.15, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.08, 'comparison': 'Worse', 'effect_size': 'large'}},
    (6, 'mariner', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.14, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.11, 'comparison': 'Worse', 'effect_size': 'large'}},
    (6, 'remus100', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.76, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.77, 'comparison': 'Better', 'effect_size': 'large'}},
    (6, 'remus100', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.74, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.84, 'comparison': 'Better', 'effect_size': 'large'}},
    (6, 'npsauv', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.6, 'comparison': 'Better', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.76, 'comparison': 'Better', 'effect_size': 'large'}},
    (7, 'mariner', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.01, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    (7, 'mariner', 'npsauv'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.02, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    (7, 'mariner', 'otter'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.01, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    (7, 'remus100', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.75, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.81, 'comparison': 'Better', 'effect_size': 'large'}},
    (7, 'remus100', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.81, 'comparison': 'Better', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.83, 'comparison': 'Better', 'effect_size': 'large'}},
    (7, 'npsauv', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.61, 'comparison': 'Better', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.53, 'comparison': 'Equal', 'effect_size': 'negligible'}},
    (8, 'mariner', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    (8, 'mariner', 'npsauv'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    (8, 'mariner', 'otter'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    (8, 'remus100', 'npsauv'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.64, 'comparison': 'Better', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.77, 'comparison': 'Better', 'effect_size': 'large'}},
    (8, 'remus100', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.65, 'comparison': 'Better', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.82, 'comparison': 'Better', 'effect_size': 'large'}},
    (8, 'npsauv', 'otter'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.69, 'comparison': 'Better', 'effect_size': 'medium'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.64, 'comparison': 'Better', 'effect_size': 'small'}},
}



# tab:rq2c_ood_comparison -- key (rudder angle deg, vessel_1, vessel_2); only 40 deg is tabulated.
RQ2C_VESSEL_PAIRS_BY_ANGLE = {
    (40, 'container', 'mariner'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.06, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.25, 'comparison': 'Worse', 'effect_size': 'large'}},
    (40, 'container', 'remus100'): {'auroc': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}, 'tnr_at_tpr95': {'p': '< 0.05', 'p_significant': True, 'a12': 0.0, 'comparison': 'Worse', 'effect_size': 'large'}},
    (40, 'mariner', 'remus100'): {'auroc': {'p': '> 0.05', 'p_significant': False, 'a12': 0.37, 'comparison': 'Worse', 'effect_size': 'small'}, 'tnr_at_tpr95': {'p': '> 0.05', 'p_significant': False, 'a12': 0.18, 'comparison': 'Worse', 'effect_size': 'large'}},
}


# Not a table: RQ2 results text, "c) Vessel and Noise" -- ranking at 40 deg only.
RQ2_VESSEL_RANKING_40DEG = (("remus100",), ("mariner",), ("container",))

# ---------------------------------------------------------------- setup tables
# tab:params -- hyperparameter values (lists are the per-vessel options printed).
MODEL_HYPERPARAMS = {
    "rnn": {"learning_rates": (0.001, 0.0025), "batch_sizes": (128, 256),
            "epochs": (600, 1000), "loss": "MSE", "optimizer": "Adam",
            "window": 60, "horizon": 60},
    "autoencoder": {"learning_rates": (0.0002, 0.001, 0.002, 0.007),
                    "batch_sizes": (16, 64, 70, 84), "epochs": (100,),
                    "loss": "MSE", "optimizer": "Adam",
                    "window": None, "horizon": None},
}

# tab:vessel_characteristics
VESSEL_CHARACTERISTICS = {
    "mariner": {"dof": 3, "controls": ("rudder angle",),
                "motion": ("surge", "sway", "yaw"),
                "maneuvers": ("waypoint", "zigzag"), "ocean_current": False},
    "container": {"dof": 4, "controls": ("rudder angle",),
                  "motion": ("surge", "sway", "yaw", "roll"),
                  "maneuvers": ("zigzag",), "ocean_current": False},
    "remus100": {"dof": 6, "controls": ("rudder angle", "stern plane angle", "propeller"),
                 "motion": ("surge", "sway", "heave", "roll", "pitch", "yaw"),
                 "maneuvers": ("waypoint", "zigzag"), "ocean_current": True},
    "npsauv": {"dof": 6, "controls": ("rudder angle", "stern plane angle",
                                      "port bow plane angle", "starboard plane angle", "propeller"),
               "motion": ("surge", "sway", "heave", "roll", "pitch", "yaw"),
               "maneuvers": ("waypoint",), "ocean_current": True},
    "otter": {"dof": 6, "controls": ("left propeller", "right propeller"),
              "motion": ("surge", "sway", "heave", "roll", "pitch", "yaw"),
              "maneuvers": ("waypoint",), "ocean_current": True},
}
