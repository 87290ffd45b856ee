"""rosbag2-compatible MCAP bags: writing raw CDR messages and reading them back (ROS-free).

A bag is a directory ``<name>/`` holding ``<name>_0.mcap`` and rosbag2's ``metadata.yaml``
(format version 9, Jazzy), the layout ``ros2 bag record -s mcap`` produces, so ``ros2 bag
info/play``, Foxglove and ``mcap``/``mcap_ros2`` all read it. Inside the MCAP file: profile
``ros2``, one schema per message type (encoding ``ros2msg``, named ``pkg/msg/Type``, the .msg
text with its dependencies appended as rosbag2 does), channels with message encoding ``cdr`` and
the ``offered_qos_profiles`` metadata (rosbag2's YAML), a ``rosbag2`` metadata record and any
number of named metadata records (the run parameters: ``shepherd_run``).

Writer choice, measured with ``nice -n 10 python bench/bag_writer.py`` (20,000 raw 1,900-byte
10H-100T SwarmStates, median of 3, this 2-core VM under load ~7 from a training job; two runs):
plain ``mcap`` Writer 31-35k msg/s uncompressed, 23-29k lz4, 16k zstd (16.9 MB instead of 39 MB);
``rosbags`` rosbag2 Writer (MCAP, uncompressed) 34-45k msg/s. Both are 10-100x what a recording
needs (one state per step, lockstep runs at a few hundred steps/s), so the deciding points are
that the plain ``mcap`` Writer is already a pinned dependency and writes the named MCAP metadata
records the run information needs (``rosbags`` writes only its own ``rosbag2`` record). Default
chunk compression zstd (2.3x smaller files). Times are int nanoseconds.
"""
from __future__ import annotations

import os
import pathlib
import re
from typing import Any, Iterator, Sequence

import yaml

ROSBAG2_VERSION = 9
RUN_METADATA = "shepherd_run"  # name of the MCAP metadata record with the run parameters
INFINITE_SEC, INFINITE_NSEC = 9223372036, 854775807  # RMW_DURATION_INFINITE as rosbag2 writes it
_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string", "wstring"}
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:<=\d+)?(?:\[[^\]]*\])?\s+")


class BagError(Exception):
    """A bag that cannot be written or read; the message is one line naming the path."""


# --- message definitions --------------------------------------------------------------------

def split_type(type_name: str) -> tuple[str, str]:
    """``'pkg/msg/Type'`` or ``'pkg/Type'`` -> ``('pkg', 'Type')``."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise BagError(f"message type {type_name!r} is not of the form pkg/msg/Type")


def full_type_name(type_name: str) -> str:
    """Canonical ROS 2 name ``pkg/msg/Type``."""
    pkg, name = split_type(type_name)
    return f"{pkg}/msg/{name}"


def _msg_file(pkg: str, name: str) -> pathlib.Path:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        path = pathlib.Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg"
    except PackageNotFoundError:
        raise BagError(f"package {pkg!r} not found on AMENT_PREFIX_PATH (needed for the {pkg}/msg/{name} schema)") from None
    if not path.is_file():
        raise BagError(f"no message definition {path}")
    return path


def _dependencies(text: str, pkg: str) -> list[str]:
    """Non-primitive field types of one .msg text, as written (``pkg/Type``), sorted like rosbag2."""
    deps = set()
    for field_type in _FIELD_TYPE.findall(text):
        if field_type in _PRIMITIVES:
            continue
        deps.add(field_type if "/" in field_type else f"{pkg}/{field_type}")
    return sorted(deps)


def message_definition(type_name: str) -> str:
    """The ``ros2msg`` schema text of ``type_name``: its .msg file, then every dependency once.

    Same layout as rosbag2's local message definition source: depth first, dependencies in sorted
    order, each preceded by a line of 80 ``=`` and ``MSG: pkg/Type``. The .msg files are read from
    the packages' share directories (ament index).
    """
    seen: set[str] = set()

    def expand(name: str) -> str:
        pkg, msg = split_type(name)
        text = _msg_file(pkg, msg).read_text()
        out = text
        for dep in _dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + "=" * 80 + "\nMSG: " + dep + "\n" + expand(dep)
        return out

    return expand(type_name)


# --- QoS ------------------------------------------------------------------------------------

def qos_profile(history: str = "keep_last", depth: int = 10, reliability: str = "reliable", durability: str = "volatile",
                liveliness: str = "automatic", deadline_ns: int | None = None, lifespan_ns: int | None = None,
                lease_ns: int | None = None) -> dict:
    """One offered QoS profile in rosbag2's v9 form (policy names as in ``rmw_qos_*_to_str``).

    Durations in ns; ``None`` (or 0, rclpy's "default") means infinite.
    """
    def duration(ns: int | None) -> dict:
        if not ns or ns >= INFINITE_SEC * 10**9 + INFINITE_NSEC:
            return {"sec": INFINITE_SEC, "nsec": INFINITE_NSEC}
        return {"sec": int(ns // 10**9), "nsec": int(ns % 10**9)}

    return {"history": history, "depth": int(depth), "reliability": reliability, "durability": durability,
            "deadline": duration(deadline_ns), "lifespan": duration(lifespan_ns), "liveliness": liveliness,
            "liveliness_lease_duration": duration(lease_ns), "avoid_ros_namespace_conventions": False}


def qos_yaml(profiles: Sequence[dict]) -> str:
    """The ``offered_qos_profiles`` channel metadata string (a YAML list, as rosbag2 writes it)."""
    return yaml.safe_dump(list(profiles), default_flow_style=False, sort_keys=False).strip() if profiles else ""


# --- writing --------------------------------------------------------------------------------

class BagWriter:
    """Writes raw CDR messages into a new rosbag2 bag directory with MCAP storage.

    ``add_topic`` once per topic, then ``write`` the serialized bytes; ``close`` (idempotent, also
    on context exit) finishes the MCAP summary and writes ``metadata.yaml``. Chunks are zstd
    compressed (rosbag2's ``zstd_fast`` preset level), which Foxglove and rosbag2 read natively.
    """

    def __init__(self, bag_dir: str | os.PathLike, compression: str = "zstd", chunk_size: int = 1 << 20) -> None:
        from mcap.writer import CompressionType, Writer

        self.bag_dir = pathlib.Path(bag_dir)
        if self.bag_dir.exists() and any(self.bag_dir.iterdir()):
            raise BagError(f"bag directory {self.bag_dir} exists and is not empty")
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.bag_dir / f"{self.bag_dir.name}_0.mcap"
        self._file = open(self.path, "wb")
        kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        if compression not in kinds:
            raise BagError(f"unknown compression {compression!r} (zstd, lz4 or none)")
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=kinds[compression])
        self._mcap.start(profile="ros2", library="shepherd_bag.bag (mcap-python)")
        self._schemas: dict[str, int] = {}
        self.topics: dict[int, dict] = {}  # channel id -> topic metadata (rosbag2 layout) + count
        self.custom_data: dict[str, str] = {}
        self.start_ns: int | None = None
        self.end_ns = 0
        self.closed = False

    def add_topic(self, topic: str, type_name: str, qos_profiles: Sequence[dict] = (), type_hash: str = "") -> int:
        """Register a topic; returns its channel id for :meth:`write`."""
        type_name = full_type_name(type_name)
        if type_name not in self._schemas:
            self._schemas[type_name] = self._mcap.register_schema(type_name, "ros2msg", message_definition(type_name).encode())
        meta = {"offered_qos_profiles": qos_yaml(qos_profiles)}
        if type_hash:
            meta["topic_type_hash"] = type_hash
        cid = self._mcap.register_channel(topic, "cdr", self._schemas[type_name], meta)
        self.topics[cid] = {"name": topic, "type": type_name, "serialization_format": "cdr",
                            "offered_qos_profiles": list(qos_profiles), "type_description_hash": type_hash, "count": 0}
        return cid

    def write(self, channel_id: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None) -> None:
        """Append one serialized message (``data``: CDR bytes as received) to a registered topic."""
        info = self.topics[channel_id]
        self._mcap.add_message(channel_id, log_time_ns, data, log_time_ns if publish_time_ns is None else publish_time_ns, info["count"])
        info["count"] += 1
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        self.end_ns = max(self.end_ns, log_time_ns)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A named MCAP metadata record (string values); also copied into metadata.yaml's custom_data."""
        data = {str(k): str(v) for k, v in data.items()}
        self._mcap.add_metadata(name, data)
        self.custom_data.update({f"{name}.{k}": v for k, v in data.items()})

    def message_count(self, topic: str | None = None) -> int:
        return sum(t["count"] for t in self.topics.values() if topic is None or t["name"] == topic)

    def bag_info(self) -> dict:
        """rosbag2's ``rosbag2_bagfile_information`` for what was written so far."""
        start = self.start_ns or 0
        duration = max(0, self.end_ns - start)
        count = self.message_count()
        return {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {"topic_metadata": {k: v for k, v in t.items() if k != "count"}, "message_count": t["count"]}
                for t in self.topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.path.name],
            "files": [{"path": self.path.name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": count}],
            "custom_data": dict(self.custom_data),
            "ros_distro": os.environ.get("ROS_DISTRO", "jazzy"),
        }

    def close(self) -> None:
        """Finish the MCAP file (summary, indexes) and write metadata.yaml. Safe to call twice."""
        if self.closed:
            return
        self.closed = True
        info = self.bag_info()
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(info, sort_keys=False)})
        self._mcap.finish()
        self._file.close()
        tmp = self.bag_dir / "metadata.yaml.tmp"
        tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, default_flow_style=False, sort_keys=False))
        tmp.replace(self.bag_dir / "metadata.yaml")

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


# --- reading --------------------------------------------------------------------------------

def mcap_path(bag: str | os.PathLike) -> pathlib.Path:
    """The MCAP file of a bag directory (via metadata.yaml, else the only ``*.mcap``), or ``bag`` itself."""
    path = pathlib.Path(bag)
    if path.is_file():
        return path
    if not path.is_dir():
        raise BagError(f"{path}: no such bag directory or .mcap file")
    meta = path / "metadata.yaml"
    if meta.is_file():
        files = load_bag_metadata(path)["relative_file_paths"]
        if len(files) != 1:
            raise BagError(f"{path}: bags split into {len(files)} files are not supported")
        return path / files[0]
    found = sorted(path.glob("*.mcap"))
    if len(found) != 1:
        raise BagError(f"{path}: expected one .mcap file, found {len(found)}")
    return found[0]


def load_bag_metadata(bag_dir: str | os.PathLike) -> dict:
    """``rosbag2_bagfile_information`` from a bag directory's metadata.yaml."""
    meta = pathlib.Path(bag_dir) / "metadata.yaml"
    try:
        return yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise BagError(f"{meta}: not a rosbag2 metadata file ({exc})") from None


def _reader(stream, decoder_factories=()):
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    try:
        return make_reader(stream, decoder_factories=list(decoder_factories))
    except McapError as exc:
        raise BagError(f"not an MCAP file ({exc})") from None


def read_metadata(bag: str | os.PathLike, name: str = RUN_METADATA) -> dict[str, str]:
    """The MCAP metadata record ``name`` ({} if absent)."""
    with open(mcap_path(bag), "rb") as f:
        for record in _reader(f).iter_metadata():
            if record.name == name:
                return dict(record.metadata)
    return {}


def iter_raw(bag: str | os.PathLike, topics: Sequence[str] | None = None) -> Iterator[tuple[Any, Any, Any]]:
    """(schema, channel, message) records in log-time order; ``message.data`` is the raw CDR."""
    from mcap.exceptions import McapError

    with open(mcap_path(bag), "rb") as f:
        try:
            yield from _reader(f).iter_messages(topics=topics, log_time_order=True)
        except McapError as exc:
            raise BagError(f"{bag}: unreadable MCAP ({exc})") from None


def iter_decoded(bag: str | os.PathLike, topics: Sequence[str] | None = None) -> Iterator[tuple[str, int, Any]]:
    """(topic, log_time_ns, decoded message) in log-time order, decoded from the embedded schemas
    by ``mcap_ros2`` (no ROS needed): fields as attributes, ``float64[]`` as lists."""
    from mcap.exceptions import McapError
    from mcap_ros2.decoder import DecoderFactory

    with open(mcap_path(bag), "rb") as f:
        try:
            for _, channel, message, decoded in _reader(f, [DecoderFactory()]).iter_decoded_messages(
                    topics=topics, log_time_order=True):
                yield channel.topic, message.log_time, decoded
        except McapError as exc:
            raise BagError(f"{bag}: unreadable MCAP ({exc})") from None


def channels(bag: str | os.PathLike) -> list[dict]:
    """One dict per channel: topic, type (schema name), schema_encoding, message_encoding, metadata, count."""
    with open(mcap_path(bag), "rb") as f:
        summary = _reader(f).get_summary()
    if summary is None:
        raise BagError(f"{bag}: MCAP file has no summary (not closed properly)")
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    out = []
    for cid, ch in sorted(summary.channels.items()):
        schema = summary.schemas.get(ch.schema_id)
        out.append({"topic": ch.topic, "type": schema.name if schema else "", "schema_encoding": schema.encoding if schema else "",
                    "message_encoding": ch.message_encoding, "metadata": dict(ch.metadata), "count": counts.get(cid, 0)})
    return out
