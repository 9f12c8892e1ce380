"""Contact-point sets on the presets: per foot and per hand, on their bodies, scaled with the subject."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("stature", [1.55, 1.7546, 1.95])
def test_each_foot_has_a_sole_of_points_from_heel_to_toe_that_scales_with_stature(stature):
    from motionspec import Skeleton

    sk = Skeleton.from_preset("sagittal-14dof", stature=stature, mass=70.0)
    q = np.zeros(sk.n_dof)
    for foot in sk.roles.feet:
        names = foot.force_points()
        assert len(names) == 14 and {sk.points[n].body for n in names} == set(foot.bodies)
        assert all(sk.points[n].kind == "contact_set" for n in names)
        p = np.array([sk.point_position(n, q) for n in names])
        heel, toe = (sk.point_position(foot.sole[i], q) for i in (0, -1))
        np.testing.assert_allclose(p[:, 2], heel[2], atol=1e-12)  # all on the sole, feet flat at q = 0
        assert np.all(np.diff(p[:, 0]) > 0)  # rear to front
        np.testing.assert_allclose([p[0, 0], p[-1, 0]], [heel[0], toe[0]], atol=1e-12)
        np.testing.assert_allclose(p[-1, 0] - p[0, 0], 0.152 * stature, rtol=1e-9)  # foot length (Winter)


@pytest.mark.parametrize("preset", ["sagittal-14dof", "sagittal-5link"])
def test_the_hand_points_are_centred_on_the_grip(preset):
    from motionspec import Skeleton

    sk = Skeleton.from_preset(preset, stature=1.75, mass=70.0)
    (hand,) = sk.roles.hands
    q = np.zeros(sk.n_dof)
    p = np.array([sk.point_position(n, q) for n in hand.contact_set])
    np.testing.assert_allclose(p.mean(axis=0), sk.point_position("grip", q), atol=1e-12)
    assert np.ptp(p[:, 2]) > 0.05  # spread along the hand, not one point


def test_a_contact_set_point_off_the_foot_is_rejected():
    from dataclasses import replace

    from motionspec import Skeleton
    from motionspec.errors import SkeletonError

    sk = Skeleton.from_preset("sagittal-14dof", stature=1.75, mass=70.0)
    right, left = sk.roles.feet
    bad = replace(sk.roles, feet=(replace(right, contact_set=("sole1_l",)), left))
    with pytest.raises(SkeletonError, match="sole1_l"):
        Skeleton("bad", sk.bodies.values(), sk.joints, sk.points.values(), roles=bad)


def test_a_foot_without_a_contact_set_uses_its_support_points():
    from motionspec.skeleton.model import Foot

    foot = Foot("f", ("a", "b"), ("heel", "ball", "toe"), supports=(("heel", "ball"), ("ball", "toe")))
    assert foot.force_points() == ("heel", "ball", "toe")
