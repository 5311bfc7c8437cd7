#!/usr/bin/env python3
"""A stand-in for a robot cell, for the ask/tell examples and tests.

Called with the parameters of one evaluation as name=value arguments (speed, force,
depth: the space of robot-cell-space.R), it "runs" 15 pick-and-place trials and prints the
percentage of successes. A real cell would move an arm; this one draws each trial's outcome
from a success probability that peaks at one setting, with the random generator seeded by
the parameters' text, so the same point always gets the same score, whichever process or
machine asks. Python's standard library only.
"""
import hashlib
import math
import random
import sys

OPTIMUM = {"speed": 0.32, "force": 22.0, "depth": 0.012}
WIDTH = {"speed": 0.15, "force": 12.0, "depth": 0.01}
TRIALS = 15


def score(args):
    params = dict(a.split("=", 1) for a in args)
    x = {name: float(params[name]) for name in OPTIMUM}
    distance = sum(((x[n] - OPTIMUM[n]) / WIDTH[n]) ** 2 for n in OPTIMUM)
    p = 0.9 * math.exp(-0.5 * distance)
    seed = int(hashlib.sha256(" ".join(args).encode()).hexdigest()[:15], 16)
    rng = random.Random(seed)
    successes = sum(rng.random() < p for _ in range(TRIALS))
    return 100.0 * successes / TRIALS


if __name__ == "__main__":
    print(repr(score(sys.argv[1:])))
