"""The committed sample bag (bags/sample) is a real run that the mcap library reads."""

from __future__ import annotations

from helpers import ROOT
from mcap.reader import make_reader

from esc.bag import bag_info
from esc.bag.types import typestore

BAG = ROOT / "bags" / "sample"


def test_sample_bag_reads_with_the_mcap_library() -> None:
    files = sorted(p.name for p in BAG.iterdir())
    assert files == ["metadata.yaml", "sample.mcap"]
    assert sum((BAG / f).stat().st_size for f in files) < 20 * 2**20
    counts: dict[str, int] = {}
    with (BAG / "sample.mcap").open("rb") as f:
        reader = make_reader(f)
        schemas = {s.name for s in reader.get_summary().schemas.values()}
        for _schema, channel, _message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert "esc_interfaces/msg/Detection2DArray" in schemas
    for name in ("/camera/color/image_raw", "/camera/depth/image_raw", "/odom", "/clock",
                 "/esc/map", "/esc/detections/objects"):
        assert counts.get(name, 0) > 10, name
    assert counts["/esc/goal"] == 1 and counts["/esc/prior"] == 2


def test_sample_bag_images_decode() -> None:
    from esc.bag import BagReader

    store = typestore()
    with BagReader(BAG) as r:
        msg = next(r.messages(["/camera/color/image_raw"]))
    img = store.deserialize_cdr(msg.data, msg.msgtype)
    assert (img.width, img.height, img.encoding) == (320, 240, "rgb8")
    assert len(img.data) == img.step * img.height
    info = bag_info(BAG)
    assert info.compression == "zstd" and info.duration_s > 10
