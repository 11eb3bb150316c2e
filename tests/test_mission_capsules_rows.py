"""SensorCapsules' row-wise plain functions (drake_quad.mission.capsules.
sensor_capsules): the falling capsules, the samples an update can change,
the per-sample arguments and fall constants; one sample (floats) and
several ((n,) rows) against hand-made records."""

import numpy as np
import pytest

from drake_quad.mission.capsules.physics import (
    _NGLOBAL, _NREC, _PREV_GRIPPER, _PREV_RELEASE, _STATUS, CapsuleLayout,
    CapsuleStatus, CapsuleWorld, capsule_drag_constant)
from drake_quad.mission.capsules.sensor_capsules import (
    capsule_samples, fall_rows, falling_capsules, samples_to_update)
from drake_quad.plants.parameters import CapsuleParams

F, G, C, H = (CapsuleStatus.FALLING, CapsuleStatus.ON_GROUND,
              CapsuleStatus.COUPLED, CapsuleStatus.IN_HAND)


def _records(statuses, held=None):
    """Record rows (9 count + 5, n) with the capsules' statuses (count, n)
    and the held input levels {slot: (n,)}."""
    statuses = np.asarray(statuses, float)
    rec = np.zeros((_NREC * len(statuses) + _NGLOBAL, statuses.shape[1]))
    for i, s in enumerate(statuses):
        rec[_NREC * i + _STATUS] = s
    for k, v in (held or {}).items():
        rec[_NREC * len(statuses) + k] = v
    return rec


def test_falling_capsules_of_one_sample():
    assert falling_capsules([float(G), float(F)], True) == ((1, None),)
    assert falling_capsules([float(G), float(F)], False) == ()
    assert falling_capsules([float(H), float(G)], True) == ()


def test_falling_capsules_of_several_samples_carry_their_mask():
    status = _records([[F, F, F], [G, F, G], [H, H, G]])[[0, _NREC,
                                                          2 * _NREC]]
    out = falling_capsules(list(status), True)
    assert [i for i, _ in out] == [0, 1]
    assert out[0][1] is None                        # every sample
    np.testing.assert_array_equal(out[1][1], [False, True, False])
    # Sample 1 frozen: capsule 1 falls in no other, capsule 0 in 0 and 2.
    out = falling_capsules(list(status), np.array([True, False, True]))
    assert len(out) == 1 and out[0][0] == 0
    np.testing.assert_array_equal(out[0][1], [True, False, True])


def test_an_update_changes_one_sample_only_for_a_fall_a_pull_or_an_edge():
    rest = _records([[G]], {_PREV_RELEASE: [1.0]})
    one = [r.item() for r in rest]
    levels = [(_PREV_RELEASE, True), (_PREV_GRIPPER, False)]
    assert samples_to_update(one, 1, levels, True) == []
    edge = [(_PREV_RELEASE, False), (_PREV_GRIPPER, False)]
    assert samples_to_update(one, 1, edge, True) == [0]
    assert samples_to_update(one, 1, edge, False) == []
    for status in (F, C):
        moving = [r.item() for r in _records([[status]],
                                             {_PREV_RELEASE: [1.0]})]
        assert samples_to_update(moving, 1, levels, True) == [0]


def test_an_update_changes_the_samples_that_need_it():
    # Sample 0 at rest, 1 with a capsule coupled, 2 with the gripper
    # closing, 3 falling but frozen.
    rec = _records([[G, C, G, F], [H, G, G, G]])
    levels = [(_PREV_RELEASE, np.zeros(4, bool)),
              (_PREV_GRIPPER, np.array([False, False, True, False]))]
    still = np.array([True, True, True, False])
    assert samples_to_update(list(rec), 2, levels, still) == [1, 2]
    assert samples_to_update(list(rec), 2, levels, True) == [1, 2, 3]


def test_per_sample_arguments_and_their_fall_constants():
    worlds = [CapsuleWorld(), CapsuleWorld(gravity=9.7, coupling_force=1.5)]
    layouts, params, got_worlds = capsule_samples(
        CapsuleLayout(), CapsuleParams(), worlds, 2)
    assert layouts == [CapsuleLayout()] * 2 and got_worlds == worlds
    mass, gravity, drag_k, pull = fall_rows(params, got_worlds)
    np.testing.assert_array_equal(gravity, [worlds[0].gravity, 9.7])
    np.testing.assert_array_equal(pull, [worlds[0].coupling_force, 1.5])
    np.testing.assert_array_equal(mass, [CapsuleParams().mass] * 2)
    np.testing.assert_array_equal(
        drag_k, [capsule_drag_constant(CapsuleParams(), w) for w in worlds])
    one = fall_rows([CapsuleParams()], [worlds[1]])
    assert all(isinstance(v, float) for v in one) and one[1] == 9.7
    with pytest.raises(ValueError, match=r"SensorCapsules\.world\[1\]"):
        capsule_samples(CapsuleLayout(), CapsuleParams(),
                        [CapsuleWorld(), CapsuleWorld(rate_hz=50.0)], 2)
