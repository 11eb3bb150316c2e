"""The camera-cost measure of the campaign floor (drake_quad.vision.frame_cost) renders
frames a mission's camera would see: the capsule is found in every one, on both fields,
and the degraded realistic frames cost the effects step that the flat field skips."""

import pytest

from drake_quad.vision.field import FieldConfig
from drake_quad.vision.frame_cost import camera_frame_cost


@pytest.mark.parametrize("realistic", [True, False])
def test_every_measured_frame_shows_the_capsule(realistic):
    cost = camera_frame_cost(FieldConfig(realistic=realistic), frames=8)
    assert cost.frames == 8 and cost.detected == 8
    assert cost.render_ms > 0 and cost.detect_ms > 0
    assert cost.total_ms == pytest.approx(cost.render_ms + cost.effects_ms + cost.detect_ms)
    if not realistic:  # no image effects on the thesis's plain scene
        assert cost.effects_ms < 0.2 * cost.detect_ms


def test_bad_frame_count_is_refused_before_any_render():
    with pytest.raises(ValueError, match=r"frames = 0 is outside \[1, 10000\]"):
        camera_frame_cost(FieldConfig(), frames=0)
