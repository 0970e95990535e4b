"""``oddit simulate`` (one mission, closed or open loop) and ``oddit dataset`` (a paper data plan)."""
from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

from .. import __version__
from ..errors import ConfigError
from .common import (FIDELITY_HELP, MAGNITUDE_HELP, WORLD_HELP, check_out, disturbance_help, disturbance_magnitude,
                     number, read_table, write_atomic, write_table)

__all__ = ["add_parsers", "write_missions_csv", "parse_initial"]


def add_parsers(sub) -> None:
    from ..sim.instruments import WORLDS
    from ..sim.scenario import DISTURBANCES
    from ..vessels import VESSEL_NAMES      # names only: no kernels are loaded for --help

    s = sub.add_parser("simulate", help="simulate one mission (closed loop, or open loop with --controls)",
                       description="Simulate one mission and write it as CSV or Parquet (SI units, rad, rpm).")
    s.add_argument("--vessel", required=True, choices=VESSEL_NAMES)
    s.add_argument("--maneuver", choices=["waypoint", "zigzag"], help="required unless --controls is given")
    s.add_argument("--rudder", type=number, metavar="DEG", help="zigzag rudder angle delta [deg] (default 20)")
    s.add_argument("--switch", type=number, metavar="DEG", help="zigzag switching heading psi [deg] (default = rudder)")
    s.add_argument("--world", default="paper", choices=WORLDS, help=WORLD_HELP)
    s.add_argument("--waves", action="store_true",
                   help="realistic world, surface vessels: add first-order wave-induced motion (docs/simulator.md)")
    s.add_argument("--disturbance", default="none", choices=DISTURBANCES, metavar="KIND", help=disturbance_help())
    s.add_argument("--magnitude", type=number, help=MAGNITUDE_HELP)
    s.add_argument("--onset", type=number, metavar="S", help="disturbance onset [s] (default: drawn from --seed)")
    s.add_argument("--current", type=number, metavar="M_S", help="normal current speed [m/s] (default 0.5 where supported)")
    s.add_argument("--current-dir", type=number, default=30.0, metavar="DEG", help="current direction [deg] (default 30)")
    s.add_argument("--vc-noise", type=number, metavar="M_S",
                   help="std of the measured current in the Vc column [m/s] (default 0.004; 0 = exact)")
    s.add_argument("--noise-rate", type=number, metavar="HZ",
                   help="sensor noise as GNSS-like fixes at HZ, held in between (default: a fresh sample at every "
                        "integration step, the paper's)")
    s.add_argument("--fidelity", default="robust", choices=["robust", "mss"], help=FIDELITY_HELP)
    s.add_argument("--vertical-current", type=number, metavar="M_S",
                   help="AUVs: vertical current w_c in BODY heave [m/s] (default 0, or MSS's 0.1 with --fidelity mss)")
    s.add_argument("--sail-on", action="store_true",
                   help="waypoint: sail on along the last bearing until --duration instead of stopping at the last "
                        "waypoint (as the MSS SIM scripts do)")
    s.add_argument("--controls", metavar="FILE", help="open loop: CSV/Parquet with t [s] and the vessel's control "
                   "columns (rad, rpm), held between rows")
    s.add_argument("--initial", metavar="K=V,...", help="initial values, e.g. u=1.5,z=10 (SI, rad)")
    s.add_argument("--duration", type=number, metavar="S", help="time limit [s] (default 3600; open loop: end of file)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--out", required=True, metavar="FILE", help="output .csv or .parquet")
    s.add_argument("--plan-out", metavar="FILE", help="also write the mission's plan (waypoints or zigzag rule, pilot "
                   "settings; no disturbance, no seed) as JSON: `oddit score --plan FILE` replays the vessel's pilot "
                   "on the log with it (the steering check)")
    s.set_defaults(func=cmd_simulate)

    d = sub.add_parser("dataset", help="simulate a paper data plan (train and test missions)",
                       description="Write DIR/train.parquet, DIR/validation.parquet, DIR/test.parquet and "
                                   "DIR/manifest.json (validation: normal and disturbed missions of their own).")
    d.add_argument("--plan", required=True, choices=["rq1", "rq2", "rq3"])
    d.add_argument("--vessel", required=True, choices=VESSEL_NAMES)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--n-train", type=int, default=20, help="normal training paths (rq1/rq3, default 20)")
    d.add_argument("--n-test", type=int, default=10, help="test paths (rq1/rq3, default 10)")
    d.add_argument("--n-val", type=int, default=7, help="disturbed validation missions, one per path "
                   "(rq1/rq3, default 7)")
    d.add_argument("--n-val-normal", type=int, default=30, help="normal validation paths, the first --n-val of "
                   "them the disturbed missions' paths (rq1/rq3, default 30: about 10 normal hours)")
    d.add_argument("--fidelity", default="robust", choices=["robust", "mss"], help=FIDELITY_HELP)
    d.add_argument("--world", default="paper", choices=WORLDS, help=WORLD_HELP)
    d.add_argument("--out", required=True, metavar="DIR")
    d.set_defaults(func=cmd_dataset)



def parse_initial(text: str | None) -> dict[str, float]:
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[name.strip()] = float(value)
            if not math.isfinite(out[name.strip()]):
                raise ValueError
        except ValueError:
            raise ConfigError(f"--initial expects name=value pairs of finite numbers like u=1.5,z=10 (SI, rad); "
                              f"got {item!r}") from None
    return out


def write_missions_csv(missions, path: str) -> None:
    """``simulate_arrays``' missions as the CSV ``simulate(...).to_csv(index=False)`` writes, byte for
    byte (floats as NumPy's shortest repr, as pandas does; ood and wp whole), without importing pandas."""
    import numpy as np

    cols = missions[0].columns
    whole = [cols.index("ood"), cols.index("wp")]

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            fh.write(",".join(("mission", *cols, "disturbance", "world")) + "\n")
            for m in missions:
                text = m.values.astype(str)
                text[np.isnan(m.values)] = ""
                for j in whole:
                    text[:, j] = m.values[:, j].astype(np.int64).astype(str)
                head, tail = f"{m.mission},", f",{m.disturbance},{m.world}\n"
                fh.writelines(head + ",".join(row) + tail for row in text.tolist())

    write_atomic(path, write)


def cmd_simulate(a: argparse.Namespace) -> int:
    from ..sim.scenario import Disturbance, Scenario
    from ..sim.simulate import simulate, simulate_arrays, simulate_open_loop
    from ..vessels import get_vessel

    from .. import validate as V

    v = get_vessel(a.vessel)
    check_out(a.out)
    if a.plan_out:
        check_out(a.plan_out, (".json",), "--plan-out")
        if a.controls:
            raise ConfigError("--plan-out writes a closed-loop mission's plan; an open-loop run (--controls) has none")
    initial = parse_initial(a.initial)
    if a.duration is not None:
        V.duration(a.duration, "--duration")
    V.seed(a.seed, "--seed")
    if a.current is not None:
        V.finite("--current", a.current, 0.0, 5.0, "m/s")
    if a.controls:
        if a.disturbance != "none":
            raise ConfigError("--controls (open loop) cannot be combined with --disturbance; drop one")
        if (a.vc_noise is not None or a.noise_rate is not None or a.fidelity != "robust" or a.sail_on
                or a.world != "paper" or a.waves):
            raise ConfigError("--vc-noise, --noise-rate, --fidelity, --world, --waves and --sail-on are closed-loop "
                              "settings; an "
                              "open-loop run (--controls) records the current you give exactly and has no autopilot")
        df = simulate_open_loop(v.name, read_table(a.controls), initial=initial, duration=a.duration,
                                Vc=a.current or 0.0, beta_c=math.radians(a.current_dir),
                                w_c=a.vertical_current or 0.0)
    else:
        if a.maneuver is None:
            raise ConfigError(f"--maneuver is required without --controls; {v.name} supports "
                              f"{', '.join(v.maneuvers)}")
        mag = disturbance_magnitude(a.disturbance, a.magnitude, a.world)
        if a.noise_rate is not None and (a.disturbance != "sensor" or a.world != "paper"):
            raise ConfigError("--noise-rate sets how the paper world's sensor noise is drawn; use it with "
                              "--disturbance sensor --world paper (the realistic world's fixes come at the "
                              "instruments' own rate)")
        dist = Disturbance(a.disturbance, mag, onset=a.onset,
                           **({"rate_hz": a.noise_rate} if a.noise_rate is not None else {}))
        kw = {}
        if a.rudder is not None:
            kw["zigzag_delta"] = math.radians(V.finite("--rudder", a.rudder, 0.0, 90.0, "deg", lo_open=True,
                                                       hi_open=True))
        if a.switch is not None:
            kw["zigzag_psi_sw"] = math.radians(V.finite("--switch", a.switch, 0.0, 180.0, "deg", lo_open=True))
        if (a.rudder is not None or a.switch is not None) and a.maneuver != "zigzag":
            raise ConfigError("--rudder/--switch set a zigzag; use --maneuver zigzag")
        if a.current is not None:
            kw["Vc"] = a.current
        if a.vc_noise is not None:
            if a.world != "paper":
                raise ConfigError("--vc-noise is the paper world's current noise; the realistic world measures the "
                                  "current with the vessel's current sensor (docs/simulator.md)")
            kw["vc_noise"] = a.vc_noise
        if a.sail_on and a.maneuver != "waypoint":
            raise ConfigError("--sail-on is for waypoint missions; a zigzag always runs until --duration")
        sc = Scenario(v.name, a.maneuver, duration=a.duration or 3600.0, initial=initial,
                      beta_c=math.radians(a.current_dir), disturbance=dist, seed=a.seed, fidelity=a.fidelity,
                      world=a.world, waves=a.waves, w_c=a.vertical_current, stop_at_last_waypoint=not a.sail_on,
                      **kw)
        if a.plan_out:
            write_atomic(a.plan_out, lambda tmp: tmp.write_text(json.dumps(sc.plan.to_dict(), indent=1) + "\n"),
                         (".json",), "--plan-out")
            print(f"wrote the mission's plan (no disturbance, no seed) to {a.plan_out}")
        if Path(a.out).suffix != ".parquet":        # CSV straight from the arrays: no pandas to import
            (m,) = simulate_arrays([sc])
            write_missions_csv([m], a.out)
            print(f"wrote {len(m.values)} rows ({m.values[-1, 0]:.0f} s) to {a.out}")
            return 0
        df = simulate([sc])
    write_table(df, a.out)
    print(f"wrote {len(df)} rows ({df['t'].iloc[-1]:.0f} s) to {a.out}")
    return 0


def cmd_dataset(a: argparse.Namespace) -> int:
    from ..sim.scenario import make_plan
    from ..sim.simulate import simulate

    plan = make_plan(a.plan, a.vessel, seed=a.seed, n_train=a.n_train, n_test=a.n_test, n_val=a.n_val,
                     n_val_normal=a.n_val_normal, fidelity=a.fidelity, world=a.world)
    out = Path(a.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {a.out} is a file; the dataset is a folder (train/validation/test.parquet, "
                          "manifest.json): give a folder path")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"--out {a.out}: cannot create the folder ({e.strerror or e})") from None
    if not os.access(out, os.W_OK):
        raise ConfigError(f"--out {a.out} is not writable; give a folder you can write to")
    parts = (("train", plan.train), ("validation", plan.validation), ("test", plan.test))
    for part, scs in parts:
        df = simulate(scs)
        write_table(df, str(out / f"{part}.parquet"))
        print(f"{part}: {len(scs)} missions, {len(df)} rows")
    manifest = {"format": 2, "plan": plan.name, "vessel": plan.vessel, "seed": a.seed, "oddit": __version__,
                "fidelity": a.fidelity, "world": a.world,
                **{part: [s.to_dict() for s in scs] for part, scs in parts}}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1))
    print(f"wrote {out}/train.parquet, validation.parquet, test.parquet, manifest.json")
    return 0
