"""``--tight``: CID on the frames' poses keeps the truth and never widens a box."""

import numpy as np
import pytest

from slam.enclosure import contains, enclosures
from slam.online import SlamSession, landmark_frame, pose_frame
from slam.simulate import lobby
from slam.tight import tight_enclosures


@pytest.mark.parametrize("seed,slices", [(31, 2), (32, 2), (33, 4)])
def test_tight_enclosures_keep_the_truth_and_never_widen(seed, slices):
    sc = lobby(seed)
    s = SlamSession.run(sc)
    lo0, hi0 = s.lo.copy(), s.hi.copy()
    base = enclosures(s)
    tight = tight_enclosures(s, base, slices=slices)
    assert np.array_equal(s.lo, lo0) and np.array_equal(s.hi, hi0)   # the session is untouched
    for k, truth in enumerate(sc.truth.poses, start=1):
        assert contains(tight[pose_frame(k)], truth), f"pose {k}"
    for name, truth in sc.truth.landmarks.items():
        if landmark_frame(name) in tight:
            assert contains(tight[landmark_frame(name)], truth), name
    for f, (lo, hi) in tight.items():
        assert np.all(lo >= base[f][0]) and np.all(hi <= base[f][1])


def test_tight_narrows_pose_5_of_the_lobby():
    sc = lobby(1)
    s = SlamSession.run(sc)
    base = enclosures(s)
    tight = tight_enclosures(s, base)
    w = lambda b: max(b[1][0] - b[0][0], b[1][1] - b[0][1])
    assert w(tight["5"]) < w(base["5"]) - 0.04


def test_tight_flag_is_parsed():
    from slam.cli import slam_parser
    assert slam_parser().parse_args(["--tight"]).tight
    assert not slam_parser().parse_args([]).tight
