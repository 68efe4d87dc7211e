"""The tests' reader of the bags `coop export` writes: the ``mcap`` library with
``mcap-ros2-support``'s CDR decoder, the other library than the writer's (``rosbags``), so
that a bag is checked by an independent reading of MCAP and CDR."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml


@dataclass
class Bag:
    """A bag read whole: per topic its schema name and its (log time [ns], message) pairs."""

    types: dict[str, str] = field(default_factory=dict)
    messages: dict[str, list[tuple[int, object]]] = field(default_factory=lambda: defaultdict(list))
    metadata: dict = field(default_factory=dict)  # metadata.yaml's rosbag2_bagfile_information
    mcap_metadata: dict[str, dict[str, str]] = field(default_factory=dict)  # MCAP metadata records

    def msgs(self, topic: str) -> list:
        return [m for _, m in self.messages[topic]]

    def log_times(self, topic: str) -> np.ndarray:
        return np.array([t for t, _ in self.messages[topic]], dtype=np.int64)


def read_bag(path: Path) -> Bag:
    """Read the bag folder ``path``: metadata.yaml and its one .mcap file."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = Bag()
    bag.metadata = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    (mcap_file,) = bag.metadata["relative_file_paths"]
    with open(path / mcap_file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            bag.types[channel.topic] = schema.name
            bag.messages[channel.topic].append((message.log_time, decoded))
        bag.mcap_metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return bag


def stamp_ns(msg) -> int:
    """The header stamp of ``msg`` [ns] (a TFMessage's: that of its first transform)."""
    header = msg.transforms[0].header if hasattr(msg, "transforms") else msg.header
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def bits(values) -> np.ndarray:
    """The float64 bits of ``values``: equal arrays of bits are equal bit for bit, NaN included."""
    return np.ascontiguousarray(np.asarray(values, dtype=np.float64)).view(np.int64)
