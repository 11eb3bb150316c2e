"""``drake-quad vision-campaign`` in quick mode: real renders of random realistic fields."""

import json

import pytest

from drake_quad.cli import main
from drake_quad.vision.campaign import VisionCampaignConfig


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("vision_campaign")
    assert main(["vision-campaign", "--quick", "--out", str(out)]) == 0
    return out, json.loads((out / "vision_campaign.json").read_text())


@pytest.mark.slow
def test_quick_campaign_writes_its_outputs(quick):
    out, data = quick
    for name in ("table.md", "detection.png", "altitudes.png", "examples.png"):
        assert (out / name).stat().st_size > 0
    assert [r["altitude"] for r in data["per_altitude"]] == [2.0, 5.0]
    assert len(data["records"]) == 8 and {r["scene"] for r in data["records"]} == {0, 1}
    table = (out / "table.md").read_text()
    assert "| 2 |" in table and "pooled" in table


def test_quick_campaign_finds_the_cap_and_takes_no_clutter_for_it(quick):
    _, data = quick
    for r in data["records"]:
        # no field clutter is taken for the cap; a plate of the cap's blue and size is, only
        # where the cap spans a few pixels (3.7 px at 5 m: no outline to tell them apart)
        if r["false_positive"]:
            assert r["taken_decoy"] is not None and r["expected_diameter_px"] < 7.0
        if r["present"]:
            assert r["correct"]
            # the expected cap size is f d / Z for the camera height above the cap (Eq 5.2)
            assert r["expected_diameter_px"] == pytest.approx(
                443.405 * 0.04 / (r["altitude"] - 0.11 - 0.12), rel=0.02)
    two = data["per_altitude"][0]
    assert two["detection"]["rate"] == 1.0
    # rates and intervals from the records, independently of the CLI's summary
    present = [r for r in data["records"] if r["altitude"] == 2.0 and r["present"]]
    assert two["detection"]["trials"] == len(present) > 0
    assert two["ground_error"]["p95"] < 0.01
    # every frame shows two shape decoys; the table counts them and the reports on them
    assert all(len(r["decoys"]) == 2 for r in data["records"])
    for d in data["shape_decoys"]:
        assert d["frames_in_view"] == sum(d["decoy"] in r["decoys"] for r in data["records"])
        assert d["false_reports"] == sum(r["taken_decoy"] == d["decoy"]
                                         for r in data["records"])


@pytest.mark.parametrize("argv, message", [
    (["--altitudes", "0.1,2"], "--altitudes"),
    (["--altitudes", "two"], "--altitudes"),
    (["--frames", "0"], "--frames"),
    (["--scenes", "500", "--frames", "10"], "--scenes"),
    (["--workers", "0"], "--workers"),
    (["--shape-decoys", "11"], "--shape-decoys"),
])
def test_bad_arguments_exit_2_naming_the_flag(argv, message, capsys, tmp_path):
    assert main(["vision-campaign", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "vision_campaign." not in err
    assert not (tmp_path / "vision_campaign.json").exists()


def test_config_rejects_a_flat_field():
    from drake_quad.vision.field import FieldConfig
    with pytest.raises(ValueError, match=r"vision_campaign\.field\.realistic"):
        VisionCampaignConfig(field=FieldConfig(realistic=False))
    with pytest.raises(ValueError, match=r"vision_campaign\.field\.read_noise"):
        VisionCampaignConfig(field=FieldConfig(read_noise=-1.0))
