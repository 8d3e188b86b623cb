"""The MuJoCo validation tables of docs/RESULTS.md, printed as markdown from the stored validation
sweeps (`bsb-explorer precompute --suite simulation`, table `simulations`) or from `bsb-explorer
validate --json` documents, and the simulated-limit-vs-BSB figure (docs/simulation_limits.png).

Run: python scripts/results_simulation.py [--db DB | VALIDATE.json ...] [--png docs/simulation_limits.png]
Every number is read from the store or the documents; nothing is computed here but counts and ratios.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

COLOURS = {("reduced", "ideal"): (31, 119, 180), ("reduced", "servo"): (255, 127, 14),
           ("op3", "ideal"): (44, 160, 44), ("op3", "servo"): (214, 39, 40),
           ("basin", "ideal"): (148, 103, 189), ("basin", "servo"): (140, 86, 75)}


def stored_documents(db: str | None) -> tuple[list[dict], list[dict]]:
    """Validation documents per family (reduced, op3 grid, basin) and variant, as `validate --json`
    prints them, from the stored rows; and the stored lifting rows."""
    from bsb_explorer import paths
    from bsb_explorer.simulation import validate
    from bsb_explorer.store import Store

    store = Store(paths.readable_db(db), readonly=True)
    docs = []
    for family, model in (("reduced", "reduced"), ("op3", "op3"), ("basin", "op3")):
        for variant in ("ideal", "servo"):
            rows = []
            for r in store.simulations(model, variant):
                if model == "op3" and (r["com_x"] is not None) != (family == "basin"):
                    continue
                condition = {"model": model, **{k: r[k] for k in r if k in ("torque_scale", "bos_scale", "mass",
                                                                              "hip_height", "step_length", "com_x",
                                                                              "direction")}}
                row = {"condition": condition, "variant": variant}
                if r["error"]:
                    rows.append({**row, "error": r["error"]})
                else:
                    grid = r["pushes"][: len(validate.K_GRID)]
                    rows.append({**row, "bsb_velocity": r["bsb_velocity"], "limit": r["limit"],
                                 "limit_upper": r["limit_upper"], "grid": grid})
            rows.sort(key=lambda r: [(v is None, v) for k, v in r["condition"].items() if k != "model"])
            if rows:
                docs.append({"model": family, "variant": variant, "rows": rows,
                             "confusion": validate.confusion([r for r in rows if "grid" in r])})
    lifting = sorted(store.simulations("lifting"), key=lambda r: (r["task"], r["constraint"], r["variant"]))
    return docs, lifting


def lifting_table(rows: list[dict]) -> str:
    lines = ["| task | constraint | variant | CoM X velocity at T1 (m/s) | BSB bound there (m/s) | outcome |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        run = r["pushes"][0] if r["pushes"] else {}
        bound = "-" if r["bsb_velocity"] is None else f"{r['bsb_velocity']:.3f}"
        lines.append(f"| {r['task']} | {r['constraint']} | {r['variant']} | {run.get('initial_velocity', 0):+.3f} | "
                     f"{bound} | {run.get('outcome', r['error'])} |")
    return "\n".join(lines)


def _condition(c: dict) -> str:
    if c["model"] == "reduced":
        return f"tau x{c['torque_scale']:g}, BoS x{c['bos_scale']:g}, {c['mass']:g} kg"
    if c.get("com_x") is not None:
        return f"{c['direction']}, CoM X {c['com_x']:+.3f} m, {c['mass']:g} kg"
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
    parser.add_argument("documents", nargs="*", help="validate --json documents (default: the stored sweeps)")
    parser.add_argument("--db", default=None, help="the store to read (default: yours or the shipped one)")
    parser.add_argument("--png", default=None)
    args = parser.parse_args()
    lifting = []
    if args.documents:
        docs = [json.loads(Path(p).read_text()) for p in args.documents]
    else:
        docs, lifting = stored_documents(args.db)
    print(confusion_table(docs))
    if lifting:
        print()
        print(lifting_table(lifting))
    for d in docs:
        print()
        print(limits_table(d))
    if args.png:
        figure(docs, Path(args.png))


if __name__ == "__main__":
    main()
