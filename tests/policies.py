"""Small observation policies used by the tests (importable as policy:tests.policies:NAME)."""

import numpy as np


def always_scan_decibel(observation, mask):
    return 7


def first_valid(observation, mask):
    return int(np.flatnonzero(mask)[0])
