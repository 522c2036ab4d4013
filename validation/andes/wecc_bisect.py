#!/usr/bin/env python3
"""The wecc speed gap between freqstudy and ANDES 2.0 bisected by model class (not run by CI).

The wecc case of compare.py (generator G5_1 tripped at 1 s, 20 s at 10 ms, `conventions
andes`) is run again with every record of some DYR model classes left out of both tools' copy
of the DYR file; a machine left without an exciter runs on constant field voltage in both, one
without a governor on constant mechanical torque. For each variant the worst speed difference
over the run and over the first 2 s after the trip is printed (and written to
`validation/andes/wecc_bisect.json`).

    python3 validation/andes/wecc_bisect.py [--only NAME ...]
"""

import argparse
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import CASES, HERE, andes_case, andes_rates, ensure_venv, filtered_dyr, freqstudy_bin, set_con  # noqa: E402
from compare import run_andes, run_freqstudy  # noqa: E402
from common import speed_differences  # noqa: E402

PSS = ("IEEEST", "ST2CUT")
EXCITERS = ("EXST1", "ESST3A", "ESDC2A")
GOVERNORS = ("IEEEG1",)

# name -> the model classes left out of both copies
VARIANTS = {
    "full": (),
    "no IEEEG1": GOVERNORS,
    "no IEEEST": ("IEEEST",),
    "no ST2CUT": ("ST2CUT",),
    "no PSS": PSS,
    "no PSS, no IEEEG1": PSS + GOVERNORS,
    "no PSS, no EXST1": PSS + ("EXST1",),
    "no PSS, no ESST3A": PSS + ("ESST3A",),
    "no PSS, no ESDC2A": PSS + ("ESDC2A",),
    "no PSS, no exciters": PSS + EXCITERS,
    "no PSS, no exciters, no IEEEG1": PSS + EXCITERS + GOVERNORS,
    "no PSS, no exciters; IEEEG1 PMAX 10": PSS + EXCITERS,
    "no PSS, no exciters; IEEEG1 UO/UC ±10": PSS + EXCITERS,
}

# name -> CON changes (model, 0-based CON, value) made in both copies after the records left out
CHANGES = {
    # IEEEG1's two ICONs (JBUS, M) come first: K is CON 2, UO 6, UC 7, PMAX 8.
    "no PSS, no exciters; IEEEG1 PMAX 10": [("IEEEG1", 8, "10")],
    "no PSS, no exciters; IEEEG1 UO/UC ±10": [("IEEEG1", 6, "10"), ("IEEEG1", 7, "-10")],
}

# Variants in which freqstudy's copy alone is changed so that it reads the data as ANDES 2.0
# does (common.andes_rates): IEEEG1's valve rates UO, UC on the system base, and in one
# variant also IEEEST's ICS 3 power input on the unit's rating.
R = "IEEEG1 UO/UC on the system base in freqstudy's copy"
RP = "IEEEG1 UO/UC on the system base and IEEEST input on the unit's rating in freqstudy's copy"
VARIANTS[R] = PSS + EXCITERS
VARIANTS[f"full, {R}"] = ()
for cls in ("IEEEST", "ST2CUT"):
    VARIANTS[f"no {cls}, {R}"] = (cls,)
VARIANTS[f"no PSS, {R}"] = PSS
VARIANTS[f"full, {RP}"] = ()
ANDES_RATES = {name for name in VARIANTS if name.endswith("freqstudy's copy")}


EARLY = 3.0  # the end of the early window: 2 s after the trip


def run(name, exe):
    case = CASES["wecc"]
    raw = andes_case(case.raw)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        dyr, dropped = filtered_dyr(andes_case(case.dyr), work / "wecc.dyr", drop_models=VARIANTS[name])
        for k, (model, con, value) in enumerate(CHANGES.get(name, [])):
            dyr, _ = set_con(dyr, work / f"changed{k}.dyr", model, con, value)
        ours = andes_rates(dyr, work / "rates.dyr", raw, "IEEEST input" in name) if name in ANDES_RATES else dyr
        _, _, fs_t, fs_speed, _, _ = run_freqstudy(exe, raw, ours, work, case.trip, 1)
        names = list(fs_speed)
        _, an_t, an_speed, _, _ = run_andes(raw, dyr, names.index(case.trip) + 1, 1)
    whole = speed_differences(names, fs_t, fs_speed, an_t, an_speed)
    cut = [i for i, t in enumerate(an_t) if t <= EARLY]
    early = speed_differences(names, fs_t, fs_speed, [an_t[i] for i in cut],
                              {g: (m, b, [ys[i] for i in cut]) for g, (m, b, ys) in an_speed.items()})
    w = max(whole.items(), key=lambda kv: kv[1]["worst"])
    e = max(early.items(), key=lambda kv: kv[1]["worst"])
    return {
        "variant": name, "records_dropped": len(dropped),
        "worst_pu": w[1]["worst"], "worst_gen": w[0], "worst_at_s": w[1]["at_s"],
        "early_worst_pu": e[1]["worst"], "early_gen": e[0], "early_at_s": e[1]["at_s"],
        "andes_end_s": an_t[-1],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", action="append", choices=list(VARIANTS))
    args = ap.parse_args()
    ensure_venv(__file__)
    exe = freqstudy_bin()
    out = HERE / "wecc_bisect.json"
    results = json.loads(out.read_text()) if out.exists() else {}
    for name in args.only or VARIANTS:
        r = run(name, exe)
        results[name] = r
        print(f"{name:34s} dropped {r['records_dropped']:3d}  worst {r['worst_pu']:.2e} ({r['worst_gen']}, {r['worst_at_s']:.2f} s)"
              f"  to {EARLY:g} s {r['early_worst_pu']:.2e} ({r['early_gen']}, {r['early_at_s']:.2f} s)", flush=True)
        out.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
