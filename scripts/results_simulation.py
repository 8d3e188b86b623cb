"""The MuJoCo validation tables of docs/RESULTS.md, printed as markdown from `bsb-explorer validate
--json` documents, and the simulated-limit-vs-BSB figure (docs/simulation_limits.png).

Run: python scripts/results_simulation.py VALIDATE.json [VALIDATE.json ...] [--png docs/simulation_limits.png]
Every number is read from the documents; nothing is computed here but counts and ratios.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

COLOURS = {("reduced", "ideal"): (31, 119, 180), ("reduced", "servo"): (255, 127, 14),
           ("op3", "ideal"): (44, 160, 44), ("op3", "servo"): (214, 39, 40)}


def _condition(c: dict) -> str:
    if c["model"] == "reduced":
        return f"tau x{c['torque_scale']:g}, BoS x{c['bos_scale']:g}, {c['mass']:g} kg"
    return f"sl {c['step_length']:g} m, hip {c['hip_height']:g} m, {c['mass']:g} kg"


def confusion_table(docs: list[dict]) -> str:
    lines = ["| model | variant | pushes | inside (k <= 1): balanced / not | outside (k > 1): balanced / not "
             "| BSB verdict right |", "|---|---|---|---|---|---|"]
    for d in docs:
        c = d["confusion"]
        lines.append(f"| {d['model']} | {d['variant']} | {c['pushes']} | {c['inside']['balanced']} / "
                     f"{c['inside']['not_balanced']} | {c['outside']['balanced']} / {c['outside']['not_balanced']} | "
                     f"{100 * c['agreement']:.1f} % |")
    return "\n".join(lines)


def limits_table(doc: dict) -> str:
    lines = [f"**{doc['model']}, {doc['variant']}**", "",
             "| condition | BSB (m/s) | largest balancing k | first failing k | outcome at k = 1.05 |",
             "|---|---|---|---|---|"]
    for r in doc["rows"]:
        if "grid" not in r:
            lines.append(f"| {_condition(r['condition'])} | - | {r['error']} | | |")
            continue
        at = {g["k"]: g["outcome"] for g in r["grid"]}
        lines.append(f"| {_condition(r['condition'])} | {r['bsb_velocity']:.3f} | {r['limit']:.3f} | "
                     f"{r['limit_upper']:.3f} | {at.get(1.05, '')} |")
    return "\n".join(lines)


def figure(docs: list[dict], path: Path, size: int = 640) -> None:
    """Simulated limit velocity (largest balancing k x BSB) against the BSB, one dot per condition."""
    from PIL import Image, ImageDraw

    pts = [(abs(r["bsb_velocity"]), abs(r["bsb_velocity"]) * r["limit"], COLOURS[(d["model"], d["variant"])])
           for d in docs for r in d["rows"] if "grid" in r]
    top = max(max(p[0], p[1]) for p in pts) * 1.1
    margin = 60
    img = Image.new("RGB", (size, size), "white")
    draw = ImageDraw.Draw(img)

    def xy(x, y):
        return margin + (size - 2 * margin) * x / top, size - margin - (size - 2 * margin) * y / top

    draw.line([xy(0, 0), xy(top, top)], fill=(150, 150, 150), width=1)  # simulated limit = BSB
    draw.rectangle([xy(0, top), xy(top, 0)], outline="black")
    for i in range(0, int(top * 10) + 1):
        draw.text((xy(i / 10, 0)[0] - 8, size - margin + 5), f"{i / 10:.1f}", fill="black")
        draw.text((10, xy(0, i / 10)[1] - 6), f"{i / 10:.1f}", fill="black")
    draw.text((size / 2 - 60, size - 25), "BSB |initial CoM X velocity| (m/s)", fill="black")
    draw.text((5, 15), "largest balancing push in MuJoCo (m/s)", fill="black")
    for x, y, colour in pts:
        cx, cy = xy(x, y)
        draw.ellipse([cx - 3, cy - 3, cx + 3, cy + 3], fill=colour)
    for i, ((model, variant), colour) in enumerate(COLOURS.items()):
        if any((d["model"], d["variant"]) == (model, variant) for d in docs):
            draw.ellipse([margin + 10, margin + 10 + 16 * i, margin + 18, margin + 18 + 16 * i], fill=colour)
            draw.text((margin + 24, margin + 8 + 16 * i), f"{model} {variant}", fill="black")
    img.save(path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("documents", nargs="+")
    parser.add_argument("--png", default=None)
    args = parser.parse_args()
    docs = [json.loads(Path(p).read_text()) for p in args.documents]
    print(confusion_table(docs))
    for d in docs:
        print()
        print(limits_table(d))
    if args.png:
        figure(docs, Path(args.png))


if __name__ == "__main__":
    main()
