"""Shape descriptors of the object library, for the landscape benchmark family.

Reads every mesh listed in inst/extdata/objects/objects.csv and writes
inst/extdata/objects/descriptors.csv: the stable descriptors of
dcf.shapes.shape_descriptors() plus `latent_grip`, a property that shape does not show
(think surface friction) which the landscape family uses to make the library's poor pair
(paper P1 / P2) a poor match in fact, not only in shape.

Run from the repository root:
    PYTHONPATH=inst/python /usr/bin/python3 data-raw/descriptors.py
"""
import csv
import os

from dcf import shapes

HERE = os.path.join("inst", "extdata", "objects")

# The poor pair: the target whose reference only looks alike. Its optimum is pushed away
# from the reference's along a fixed direction of the benchmark.
LATENT_GRIP = {"P1": 0.35}


def main():
    with open(os.path.join(HERE, "objects.csv"), newline="") as f:
        objects = list(csv.DictReader(f))
    rows = []
    for obj in objects:
        vertices, faces = shapes.read_mesh(os.path.join(HERE, obj["file"]))
        d = shapes.shape_descriptors(vertices, faces)
        row = {"name": obj["name"]}
        row.update({k: "%.6g" % d[k] for k in shapes.DESCRIPTOR_NAMES})
        row["latent_grip"] = LATENT_GRIP.get(obj["paper_name"], 0.0)
        rows.append(row)
    with open(os.path.join(HERE, "descriptors.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print("wrote %d rows to %s" % (len(rows), os.path.join(HERE, "descriptors.csv")))


if __name__ == "__main__":
    main()
