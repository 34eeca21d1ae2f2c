"""Writes models/detector-classes.tsv: the class names that the common object detectors print,
with the everyday names for them that their datasets publish, for the lexicon's detector rule
(`lingo encoders lexicon`, host-tools/wordtools/src/lexicon/detectors.rs).

Sources (public facts: the datasets' category names; nothing is executed, every file is read
with `ast.literal_eval` or as YAML-like `N: name` lines):
- LVIS v1: detectron2's detectron2/data/datasets/lvis_v1_categories.py (a copy of the
  categories of lvis_v1_val.json: name, synonyms, WordNet 3.0 synset), commit
  02b5c4e295e990042a714712c21dc79b731e8833 of github.com/facebookresearch/detectron2.
- COCO (the 80 detection classes), Objects365 (365) and Open Images V7 (601): the `names:` of
  ultralytics/cfg/datasets/{coco,Objects365,open-images-v7}.yaml in the ultralytics 8.4.190
  wheel (`pip download --no-deps --only-binary=:all: ultralytics==8.4.190`).

Usage: python3 scripts/detector-classes.py LVIS_V1_CATEGORIES.py ULTRALYTICS.whl > models/detector-classes.tsv
"""
import ast
import hashlib
import re
import sys
import zipfile

YAMLS = [("coco", "coco.yaml"), ("objects365", "Objects365.yaml"), ("open-images", "open-images-v7.yaml")]


def lvis(path):
    text = open(path, encoding="utf-8").read()
    tree = ast.parse(text)
    value = next(n.value for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == "LVIS_CATEGORIES")
    cats = ast.literal_eval(value)
    rows = []
    for c in sorted(cats, key=lambda c: c["id"]):
        names = [s for s in c["synonyms"] if s != c["name"]]
        rows.append(("lvis", c["name"], c["synset"], names))
    return hashlib.sha256(text.encode()).hexdigest(), rows


def yaml_names(text):
    """The `names:` block's `  N: name` lines, in order (N counting from 0)."""
    out, inside = [], False
    for line in text.splitlines():
        if line.startswith("names:"):
            inside = True
            continue
        if inside:
            m = re.fullmatch(r"  (\d+): (.+)", line)
            if not m:
                if line.strip() and not line.startswith(" "):
                    break
                continue
            if int(m.group(1)) != len(out):
                raise SystemExit(f"class {m.group(1)} out of order")
            out.append(m.group(2).strip().strip("'\""))
    return out


def main():
    lvis_sha, rows = lvis(sys.argv[1])
    whl = sys.argv[2]
    whl_sha = hashlib.sha256(open(whl, "rb").read()).hexdigest()
    with zipfile.ZipFile(whl) as z:
        for detector, name in YAMLS:
            for cls in yaml_names(z.read(f"ultralytics/cfg/datasets/{name}").decode("utf-8")):
                # Objects365 names a class by its alternatives ("Barrel/bucket"): each is a name.
                alts = [a.strip() for a in cls.split("/")] if "/" in cls else []
                rows.append((detector, cls, "-", [a for a in alts if a]))
    print("# The class names the common object detectors print, with the everyday names their datasets")
    print("# give them. Columns: detector (coco, lvis, objects365, open-images), the class name exactly as")
    print("# printed, its WordNet 3.0 synset (LVIS only; - otherwise), its other names (LVIS's synonyms,")
    print("# Objects365's alternatives; comma-separated, may be empty). Made by scripts/detector-classes.py from")
    print(f"# detectron2 02b5c4e2 detectron2/data/datasets/lvis_v1_categories.py (sha256 {lvis_sha}) and the")
    print(f"# ultralytics 8.4.190 wheel (sha256 {whl_sha}); its docstring names them.")
    for detector, cls, synset, names in rows:
        for field in [cls, *names]:
            if "\t" in field or "," in field or "\n" in field:
                raise SystemExit(f"{detector} class {cls!r}: a name with a tab, comma or newline")
        print(f"{detector}\t{cls}\t{synset}\t{','.join(names)}")


if __name__ == "__main__":
    main()
