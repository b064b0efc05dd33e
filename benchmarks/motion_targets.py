"""Issue 11's temporal targets, checked against a motion sweep's motion_sweep.json:

    PYTHONPATH=src python benchmarks/motion_targets.py motion/motion_sweep.json [--ratio 0.25]

prints the table (setting: JOD, temporal error per band, added flicker beyond 10 deg, static error
beyond 10 deg, fovea PSNR, rays, ms) and each target as met / missed with the numbers it compares.
"""

from __future__ import annotations

import argparse
import json
import sys

BANDS = ("10_20", "20_40", "40_plus")


def _num(v):
    return float("inf") if v == "inf" else (float("-inf") if v == "-inf" else v)


def targets(doc: dict, ratio: float = 0.25) -> list[tuple[str, bool | None, str]]:
    rows = {(r["ratio"], r["taa"]): {k: _num(v) for k, v in r.items()} for r in doc["rows"]}
    out = []
    on, off, full, full_taa = rows.get((ratio, True)), rows.get((ratio, False)), rows.get((None, False)), rows.get((None, True))
    if on and off and full:
        bands = [b for b in BANDS if on[f"temporal_{b}"] is not None]
        ok = all(on[f"temporal_{b}"] <= 0.5 * off[f"temporal_{b}"] and on[f"temporal_{b}"] < full[f"temporal_{b}"]
                 for b in bands)
        detail = "; ".join(f"{b}: {on[f'temporal_{b}']:.2f} vs 0.5 x {off[f'temporal_{b}']:.2f}, full {full[f'temporal_{b}']:.2f}"
                           for b in bands)
        out.append((f"temporal error beyond 10 deg, ratio {ratio:g} + TAA <= 0.5 x without and < full 1 spp", ok, detail))
    if on and off and full and on.get("added_flicker_10_20") is not None:
        # the same comparison in added flicker (change the truth lacks): not one of the issue's targets
        bands = [b for b in BANDS if on[f"added_flicker_{b}"] is not None]
        ok = all(on[f"added_flicker_{b}"] <= 0.5 * off[f"added_flicker_{b}"] and on[f"added_flicker_{b}"] < full[f"added_flicker_{b}"]
                 for b in bands)
        detail = "; ".join(f"{b}: {on[f'added_flicker_{b}']:.2f} vs 0.5 x {off[f'added_flicker_{b}']:.2f}, "
                           f"full {full[f'added_flicker_{b}']:.2f}" for b in bands)
        out.append((f"(for reference) added flicker beyond 10 deg, ratio {ratio:g} + TAA <= 0.5 x without and < full 1 spp",
                    ok, detail))
    if full and full_taa:
        bands = [b for b in BANDS if full[f"temporal_{b}"] is not None]
        ok = all(full_taa[f"temporal_{b}"] <= 0.6 * full[f"temporal_{b}"] for b in bands)
        detail = "; ".join(f"{b}: {full_taa[f'temporal_{b}']:.2f} vs 0.6 x {full[f'temporal_{b}']:.2f}" for b in bands)
        detail += f"; pooled: {full_taa['temporal_beyond_10']:.2f} vs {full['temporal_beyond_10']:.2f}"
        out.append(("full resolution + TAA: temporal error <= 0.6 x without (every band beyond 10 deg)", ok, detail))
    pairs = [(k[0], rows[(k[0], True)], v) for k, v in rows.items() if not k[1] and (k[0], True) in rows]
    ok = all(t["static_beyond_10"] < n["static_beyond_10"] for _, t, n in pairs)
    out.append(("static error beyond 10 deg lower with TAA", ok,
                "; ".join(f"{'full' if r is None else r}: {t['static_beyond_10']:.2f} vs {n['static_beyond_10']:.2f}"
                          for r, t, n in pairs)))
    if on and on.get("jod") is not None:
        ok = on["jod"] >= 9.5 and all(t["jod"] >= n["jod"] for _, t, n in pairs)
        out.append((f"video JOD at ratio {ratio:g} + TAA >= 9.5, TAA >= no TAA at every ratio", ok,
                    f"{on['jod']:.2f}; " + "; ".join(f"{'full' if r is None else r}: {t['jod']:.2f} vs {n['jod']:.2f}"
                                                     for r, t, n in pairs)))
    else:
        out.append(("video JOD", None, f"not measured: {doc['header'].get('jod_skipped')}"))
    ok = all(t["fovea_psnr"] >= n["fovea_psnr"] for _, t, n in pairs)
    out.append(("fovea PSNR not lower with TAA", ok,
                "; ".join(f"{'full' if r is None else r}: {t['fovea_psnr']:.2f} vs {n['fovea_psnr']:.2f}" for r, t, n in pairs)))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("json")
    p.add_argument("--ratio", type=float, default=0.25)
    a = p.parse_args(argv)
    doc = json.load(open(a.json))
    h = doc["header"]
    print(f"{h.get('scene')} {h.get('path')} {h.get('gaze')}: {h['frames']} frames at {h['fps']:g} fps, "
          f"{h['width']}x{h['height']} per eye ({h.get('preset')}), ground truth {doc['ground_truth']['spp']} spp, {h['device']}")
    added = "added_flicker_10_20" in doc["rows"][0] if doc["rows"] else False  # sweeps before it lack it
    print("| setting | JOD | T 0-5 | T 5-10 | T 10-20 | T 20-40 | T 40+ |" + (" F 10-20 | F 20-40 | F 40+ |" if added else "")
          + " S >10 | PSNR fovea | rays | ms |")
    print("|---" * (11 + 3 * added) + "|")
    for r in doc["rows"]:
        f = lambda v, s=".2f": "-" if v is None else format(_num(v), s)  # noqa: E731
        print(f"| {r['setting']} | {f(r['jod'])} | " + " | ".join(f(r[f'temporal_{b}']) for b in
              ("0_5", "5_10", "10_20", "20_40", "40_plus")) +
              ("".join(f" | {f(r[f'added_flicker_{b}'])}" for b in BANDS) if added else "") +
              f" | {f(r['static_beyond_10'])} | {f(r['fovea_psnr'])} | {f(r['rays_primary'], '.0f')} | {f(r['ms_per_frame'], '.0f')} |")
    for name, ok, detail in targets(doc, a.ratio):
        print(f"{'MET   ' if ok else ('n/a   ' if ok is None else 'MISSED')} {name}: {detail}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
