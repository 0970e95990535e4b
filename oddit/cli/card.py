"""``oddit vessel-card`` (draft a vessel card from a log's header and values, oddit.cards) and ``oddit inject``
(a sensor fault written into a log, oddit.inject)."""
from __future__ import annotations

import sys

from .common import check_out, number, read_table

__all__ = ["add_parsers"]


def add_parsers(sub) -> None:
    c = sub.add_parser("vessel-card", help="draft a vessel card (TOML) from a log",
                       description="Draft a vessel card from a log's header and values: which column is which canonical "
                                   "quantity (time, positions, velocities, angles, rudder, propellers, current), the "
                                   "unit each is in (from '[unit]', '(unit)' or a '_deg' suffix, else judged from the "
                                   "values) and the twin's states and controls. Prints what it guessed; check the "
                                   "card, and set the vessel's length, before training on it (docs/cards.md).")
    c.add_argument("--from", dest="log", required=True, metavar="LOG", help="a CSV or Parquet log")
    c.add_argument("--name", default="my-vessel", help="the vessel's name (default my-vessel)")
    c.add_argument("--length", type=number, default=10.0, metavar="M",
                   help="the vessel's length [m] (default 10: a placeholder, set it)")
    c.add_argument("--out", metavar="CARD", help="write the card here (.toml); default print it")
    c.set_defaults(func=cmd_vessel_card)
    add_inject_parser(sub)


def cmd_vessel_card(a) -> int:
    from ..cards import card_toml, draft_card, save_card

    out = check_out(a.out, (".toml",)) if a.out else None
    card, notes = draft_card(read_table(a.log), name=a.name, length_m=a.length)
    for k, note in notes.items():
        print(f"{k}: {note}", file=sys.stderr)
    comments = {k: v for k, v in notes.items() if k in card.columns}
    if out is None:
        sys.stdout.write(card_toml(card, comments))
    else:
        save_card(card, out, comments)
        print(f"wrote {out}", file=sys.stderr)
    return 0


def add_inject_parser(sub) -> None:
    from ..inject import KINDS

    j = sub.add_parser("inject", help="inject a sensor fault into a log, adding an ood label",
                       description="Write a copy of a log with a fault in its own columns and units and an ood column "
                                   "(1 while the fault is active), for calibrating and evaluating a twin on real logs. "
                                   "The fault changes what the instruments report, never the motion: it stands for a "
                                   "sensor fault, not for an actuator fault that changes how the vessel moves "
                                   "(docs/cards.md). Kinds: " + "; ".join(f"{k}: {v}" for k, v in KINDS.items()) + ".")
    j.add_argument("--card", required=True, metavar="CARD|VESSEL", help="the log's vessel card, or a simulated vessel")
    j.add_argument("--input", required=True, metavar="LOG", help="a CSV or Parquet log")
    j.add_argument("--kind", required=True, choices=tuple(KINDS), help="the fault")
    j.add_argument("--onset", required=True, type=number, metavar="S", help="seconds from each mission's first sample")
    j.add_argument("--magnitude", metavar="M", help="GNSS kinds: metres, or ship lengths as 0.1L; control kinds: the "
                                                   "column's unit in the log (drift: per minute)")
    j.add_argument("--control", metavar="NAME", help="control kinds: the control (canonical or the log's column name)")
    j.add_argument("--duration", type=number, metavar="S", help="seconds the fault lasts (default to the mission's end)")
    j.add_argument("--seed", type=int, default=0, help="seed of the noise and the jump's direction (default 0)")
    j.add_argument("--out", required=True, metavar="LOG2", help="the log with the fault (.csv or .parquet)")
    j.set_defaults(func=cmd_inject)


def cmd_inject(a) -> int:
    from ..cards import card_from
    from ..inject import inject, parse_magnitude
    from .common import write_table

    check_out(a.out)
    card = card_from(a.card)
    magnitude = parse_magnitude(a.magnitude, a.kind, card)
    out = inject(read_table(a.input), card, a.kind, a.onset, magnitude, a.control, a.duration, a.seed)
    write_table(out, a.out)
    print(f"{a.kind} from {a.onset:g} s: {int(out['ood'].sum())} of {len(out)} rows labelled ood; wrote {a.out}",
          file=sys.stderr)
    return 0
