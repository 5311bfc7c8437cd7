"""Builds the project's object library, inst/extdata/objects/: 16 OBJ meshes and objects.csv.

They mirror the objects of the paper's experiment (Fig. 6 and Table II of "Against Amnesic
Robots"): 10 targets and 6 known references in the paper's pairing. The paper's meshes come
from private and licensed databases, and their shapes are not described beyond their class,
so each is replaced by a procedural part of the family that fits its role:

- A and C1 share the reference C2: three elbow tubes (the real-robot part is an elbowed tube).
- D and its reference D': two L-brackets.
- P1 and P2, the deliberately poor pair: a flange with a hub and a thick ring; both are round,
  flat and pierced, but they are not the same kind of part.
- hammer_j, m1109, m1110, m1111 share the reference hammer_t: five hammers (claw, long claw,
  mallet, sledge, slim), as the paper's "hammer" class.
- m784 and its reference m782: two mugs (our choice: the paper does not say what they are).
- coke and its reference bathDet: a soda bottle and a flat detergent bottle.

Run from the package root:  /usr/bin/python3 data-raw/objects.py
Deterministic: no randomness at all (the parameters are fixed below).
"""

import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "inst", "python"))

from dcf import shapes  # noqa: E402

OUT = os.path.join(ROOT, "inst", "extdata", "objects")

# name, role, reference, label, family, paper name, generator parameters (metres, degrees)
OBJECTS = [
    ("elbow_tube_wide", "target", "elbow_tube_90", "elbow_tube", "elbow_tube", "A",
     dict(outer_radius=0.018, inner_radius=0.013, bend_radius=0.06, angle=90.0,
          leg1=0.02, leg2=0.02)),
    ("elbow_tube_short", "target", "elbow_tube_90", "elbow_tube", "elbow_tube", "C1",
     dict(outer_radius=0.012, inner_radius=0.009, bend_radius=0.025, angle=110.0,
          leg1=0.01, leg2=0.045)),
    ("elbow_tube_90", "reference", "", "elbow_tube", "elbow_tube", "C2",
     dict(outer_radius=0.015, inner_radius=0.011, bend_radius=0.035, angle=90.0,
          leg1=0.03, leg2=0.03)),
    ("l_bracket_wide", "target", "l_bracket_narrow", "bracket", "bracket", "D",
     dict(leg_a=0.07, leg_b=0.05, thickness=0.008, width=0.06)),
    ("l_bracket_narrow", "reference", "", "bracket", "bracket", "D'",
     dict(leg_a=0.08, leg_b=0.06, thickness=0.006, width=0.03)),
    ("flange_hub", "target", "ring_thick", "flange", "flange", "P1",
     dict(radius=0.045, bore_radius=0.015, thickness=0.01, hub_radius=0.025,
          hub_height=0.02)),
    ("ring_thick", "reference", "", "ring", "ring", "P2",
     dict(major_radius=0.035, minor_radius=0.012)),
    ("hammer_claw_long", "target", "hammer_claw", "hammer", "hammer", "hammer_j",
     dict(handle_length=0.33, handle_radius=0.013, head_length=0.12, head_width=0.03,
          head_height=0.03, head_offset=-0.1, head_shape="box")),
    ("hammer_mallet", "target", "hammer_claw", "hammer", "hammer", "m1109",
     dict(handle_length=0.25, handle_radius=0.013, head_length=0.09, head_width=0.045,
          head_height=0.045, head_offset=0.0, head_shape="cylinder")),
    ("hammer_sledge", "target", "hammer_claw", "hammer", "hammer", "m1110",
     dict(handle_length=0.24, handle_radius=0.014, head_length=0.12, head_width=0.045,
          head_height=0.045, head_offset=0.0, head_shape="box")),
    ("hammer_slim", "target", "hammer_claw", "hammer", "hammer", "m1111",
     dict(handle_length=0.3, handle_radius=0.009, head_length=0.09, head_width=0.022,
          head_height=0.024, head_offset=0.15, head_shape="box")),
    ("hammer_claw", "reference", "", "hammer", "hammer", "hammer_t",
     dict(handle_length=0.28, handle_radius=0.012, head_length=0.11, head_width=0.028,
          head_height=0.03, head_offset=0.1, head_shape="box")),
    ("mug_tall", "target", "mug_wide", "mug", "mug", "m784",
     dict(radius=0.038, height=0.1, wall=0.004, handle_reach=0.022, handle_span=0.06,
          handle_radius=0.005)),
    ("mug_wide", "reference", "", "mug", "mug", "m782",
     dict(radius=0.045, height=0.08, wall=0.005, handle_reach=0.025, handle_span=0.05,
          handle_radius=0.005)),
    ("bottle_soda", "target", "bottle_detergent", "bottle", "bottle", "coke",
     dict(radius=0.033, body_height=0.12, shoulder_height=0.035, neck_radius=0.012,
          neck_height=0.025, aspect=1.0, cap=True)),
    ("bottle_detergent", "reference", "", "bottle", "bottle", "bathDet",
     dict(radius=0.045, body_height=0.14, shoulder_height=0.03, neck_radius=0.014,
          neck_height=0.02, aspect=0.55, cap=True)),
]


def main():
    os.makedirs(OUT, exist_ok=True)
    rows = []
    for name, role, ref, label, family, paper, params in OBJECTS:
        v, f = shapes.make_shape(family, params)
        pj = shapes.params_json(params)
        comment = ("dcf object library: %s (%s, paper object %s), metres, z up\n"
                   "family %s, parameters %s" % (name, label, paper, family, pj))
        # Micrometres, as the library was first written: the embeddings, descriptors and
        # protocols shipped were computed from these very files.
        shapes.write_obj(os.path.join(OUT, name + ".obj"), v, f, comment=comment,
                         vertex_format="%.6f")
        rows.append(dict(name=name, role=role, reference=ref, label=label, family=family,
                         paper_name=paper, file=name + ".obj", n_vertices=len(v),
                         n_faces=len(f), params=pj))
    with open(os.path.join(OUT, "objects.csv"), "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print("wrote %d objects to %s" % (len(rows), OUT))


if __name__ == "__main__":
    main()
