"""Detection: scorers, checks and combinators joined by one grammar of names, the decisions that
turn a score into an alarm, the ``Detector`` that makes every alarm, and each twin's calibration
with its recommended detector.  Torch-free: it reads the twin's public frames only.

Modules, in the order they build on each other: ``decision`` (threshold rules, alarm logic,
``Decision``), ``scorers`` (ODDIT, the paper's baselines, ours), ``checks`` (position, steering),
``combine`` (a check folded in, a hold), ``registry`` (names and grammar), ``detector``
(``Detector`` = scorer + decision), ``envelope`` (the normal state envelope that dates OOD arrival),
``calibration`` (the calibration file, read only), ``recommend`` (which installed twin a name means).
"""
