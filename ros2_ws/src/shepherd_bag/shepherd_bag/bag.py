"""rosbag2-compatible MCAP bags: writing raw CDR messages and reading them back (ROS-free).

A bag is a directory ``<name>/`` holding ``<name>_0.mcap`` and rosbag2's ``metadata.yaml``
(format version 9, Jazzy), the layout ``ros2 bag record -s mcap`` produces, so ``ros2 bag
info/play``, Foxglove and ``mcap``/``mcap_ros2`` all read it. Inside the MCAP file: profile
``ros2``, one schema per message type (encoding ``ros2msg``, named ``pkg/msg/Type``, the .msg
text with its dependencies appended as rosbag2 does), channels with message encoding ``cdr`` and
the ``offered_qos_profiles`` metadata (rosbag2's YAML), a ``rosbag2`` metadata record and any
number of named metadata records (the run parameters: ``shepherd_run``).

Writer choice: the plain ``mcap`` Writer and ``rosbags``' rosbag2 Writer both write far more
messages per second than a recording needs (one state per step; ``bench/bag_writer.py``,
``results/bag_writer.json``), so the deciding points are that the plain ``mcap`` Writer is
already a pinned dependency and writes the named MCAP metadata records the run information
needs (``rosbags`` writes only its own ``rosbag2`` record). Default chunk compression zstd
(smaller files at a writing speed still well above need). Times are int nanoseconds.

Durability: the writer ends a chunk and flushes the file at least every ``flush_interval_s``
(default 1 s), so a recorder killed with SIGKILL loses at most that last second. Such a file has
no summary or footer; every reader here then falls back to a sequential read (``mcap``'s
StreamReader) that stops at the first incomplete record, and :func:`truncation` says how much was
recovered. :func:`shepherd_bag.recover.recover` rewrites a truncated bag as a well-formed one
(summary, metadata.yaml).
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import os
import pathlib
import time
from typing import Any, Iterator, Sequence

import yaml

from shepherd_bag.errors import BagError
from shepherd_bag.schemas import full_type_name, message_definition, qos_yaml

ROSBAG2_VERSION = 9
RUN_METADATA = "shepherd_run"  # name of the MCAP metadata record with the run parameters
RECORDING_METADATA = "shepherd_recording"  # written at close: states, expected_states, episodes_done, interrupted
RECOVERY_METADATA = "shepherd_recovery"  # written by recover(): what was read from a truncated file
MCAP_MAGIC = b"\x89MCAP0\r\n"


# --- writing --------------------------------------------------------------------------------


class BagWriter:
    """Writes raw CDR messages into a new rosbag2 bag directory with MCAP storage.

    ``add_topic`` once per topic, then ``write`` the serialized bytes; ``close`` (idempotent, also
    on context exit) finishes the MCAP summary and writes ``metadata.yaml``. Chunks are zstd
    compressed (rosbag2's ``zstd_fast`` preset level), which Foxglove and rosbag2 read natively.
    A chunk ends when it holds ``chunk_size`` bytes or, at the next write, ``flush_interval_s``
    after the last flush (0: only by size); each chunk is flushed to the file at once, so after a
    SIGKILL every complete chunk is readable. ``file_name``: the MCAP file inside ``bag_dir``
    (default ``<dir name>_0.mcap``, as rosbag2 names it).
    """

    def __init__(
        self,
        bag_dir: str | os.PathLike,
        compression: str = "zstd",
        chunk_size: int = 1 << 20,
        flush_interval_s: float = 1.0,
        file_name: str | None = None,
    ) -> None:
        from mcap.writer import CompressionType, Writer

        self.bag_dir = pathlib.Path(bag_dir)
        if self.bag_dir.exists() and any(self.bag_dir.iterdir()):
            raise BagError(f"bag directory {self.bag_dir} exists and is not empty")
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.bag_dir / (file_name or f"{self.bag_dir.name}_0.mcap")
        self._file = open(self.path, "wb")
        self.flush_interval_ns = int(flush_interval_s * 1e9)
        self._flushed_at = time.monotonic_ns()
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

    def add_topic(
        self,
        topic: str,
        type_name: str,
        qos_profiles: Sequence[dict] = (),
        type_hash: str = "",
        schema_text: bytes | None = None,
    ) -> int:
        """Register a topic; returns its channel id for :meth:`write`. ``schema_text``: the ros2msg
        definition (default: built from the ament index by :func:`message_definition`)."""
        type_name = full_type_name(type_name)
        if type_name not in self._schemas:
            text = schema_text if schema_text is not None else message_definition(type_name).encode()
            self._schemas[type_name] = self._mcap.register_schema(type_name, "ros2msg", text)
        meta = {"offered_qos_profiles": qos_yaml(qos_profiles)}
        if type_hash:
            meta["topic_type_hash"] = type_hash
        cid = self._mcap.register_channel(topic, "cdr", self._schemas[type_name], meta)
        self.topics[cid] = {
            "name": topic,
            "type": type_name,
            "serialization_format": "cdr",
            "offered_qos_profiles": list(qos_profiles),
            "type_description_hash": type_hash,
            "count": 0,
        }
        return cid

    def write(self, channel_id: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None) -> None:
        """Append one serialized message (``data``: CDR bytes as received) to a registered topic."""
        info = self.topics[channel_id]
        self._mcap.add_message(
            channel_id, log_time_ns, data, log_time_ns if publish_time_ns is None else publish_time_ns, info["count"]
        )
        info["count"] += 1
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        self.end_ns = max(self.end_ns, log_time_ns)
        if self.flush_interval_ns and time.monotonic_ns() - self._flushed_at >= self.flush_interval_ns:
            self.flush()

    def flush(self) -> None:
        """End the current chunk and write it to the file (readable after a crash from now on)."""
        self._mcap.flush()
        self._flushed_at = time.monotonic_ns()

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
            "files": [
                {
                    "path": self.path.name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }
            ],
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


@dataclasses.dataclass
class Truncation:
    """How much of an MCAP file without summary (writer killed) a sequential read recovered."""

    path: pathlib.Path
    messages: int  # messages in the complete chunks
    readable_bytes: int  # the first incomplete record starts here
    file_bytes: int
    first_log_time_ns: int | None
    last_log_time_ns: int | None
    reason: str  # why the read stopped (the reader's error, one line)

    def describe(self) -> str:
        """One line: what was recovered and where the file stops."""
        return (
            f"{self.path.name} was not closed (no MCAP summary: the recorder was killed?): "
            f"recovered {self.messages} messages "
            f"from the complete chunks, {self.readable_bytes} of {self.file_bytes} bytes "
            f"readable; stops at: {self.reason}"
        )


@dataclasses.dataclass
class SequentialRead:
    """Every record of an MCAP file read front to back: schemas and channels by id, messages in file order."""

    schemas: dict[int, Any]
    channels: dict[int, Any]
    messages: list[Any]
    metadata: list[tuple[str, dict[str, str]]]
    truncation: Truncation | None  # None when the file ended with its footer


def is_complete(path: str | os.PathLike) -> bool:
    """True when the MCAP file ends with its footer and closing magic (the writer finished it)."""
    path = pathlib.Path(path)
    size = path.stat().st_size
    if size < 2 * len(MCAP_MAGIC):
        return False
    with open(path, "rb") as f:
        f.seek(size - len(MCAP_MAGIC))
        return f.read() == MCAP_MAGIC


@functools.lru_cache(maxsize=2)
def _read_sequential(path: str, size: int, mtime_ns: int) -> SequentialRead:
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    schemas, chans, messages, metadata = {}, {}, [], []
    reason, readable = "", 0
    with open(path, "rb") as f:
        reader = StreamReader(f, record_size_limit=size)
        try:
            for record in reader.records:
                if isinstance(record, Message):
                    messages.append(record)
                elif isinstance(record, Channel):
                    chans[record.id] = record
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Metadata):
                    metadata.append((record.name, dict(record.metadata)))
                readable = f.tell()
            readable = size
        except (
            Exception
        ) as exc:  # any record that cannot be read ends the readable part (EOF, garbage length, bad chunk)
            if readable == size:
                reason = "the end of the file, right after a complete chunk (no summary, no footer)"
            else:
                reason = (
                    f"an incomplete record at byte {readable} "
                    f"({type(exc).__module__}.{type(exc).__name__}: {first_line(exc)})"
                )
    truncation = None
    if reason or not is_complete(path):
        times = [m.log_time for m in messages]
        truncation = Truncation(
            pathlib.Path(path),
            len(messages),
            readable,
            size,
            min(times, default=None),
            max(times, default=None),
            reason or "the file ends without its footer",
        )
    return SequentialRead(schemas, chans, messages, metadata, truncation)


def read_sequential(bag: str | os.PathLike) -> SequentialRead:
    """All records of the bag's MCAP file, read front to back (works on a truncated file; cached)."""
    path = mcap_path(bag)
    st = path.stat()
    return _read_sequential(str(path), st.st_size, st.st_mtime_ns)


def truncation(bag: str | os.PathLike) -> Truncation | None:
    """None for a finished MCAP file, else what a sequential read of it recovered."""
    path = mcap_path(bag)
    return None if is_complete(path) else read_sequential(path).truncation


def first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def _sequential_messages(bag, topics: Sequence[str] | None) -> Iterator[tuple[Any, Any, Any]]:
    """(schema, channel, message) of a truncated file in log-time order (stable: file order on ties)."""
    seq = read_sequential(bag)
    wanted = None if topics is None else set(topics)
    picked = [m for m in seq.messages if wanted is None or seq.channels[m.channel_id].topic in wanted]
    for m in sorted(picked, key=lambda m: m.log_time):
        channel = seq.channels[m.channel_id]
        yield seq.schemas.get(channel.schema_id), channel, m


def _reader(stream, decoder_factories=()):
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    try:
        return make_reader(stream, decoder_factories=list(decoder_factories))
    except McapError as exc:
        raise BagError(f"not an MCAP file ({exc})") from None


def read_metadata(bag: str | os.PathLike, name: str = RUN_METADATA) -> dict[str, str]:
    """The MCAP metadata record ``name`` ({} if absent)."""
    if truncation(bag) is not None:
        return next((dict(data) for n, data in read_sequential(bag).metadata if n == name), {})
    with open(mcap_path(bag), "rb") as f:
        for record in _reader(f).iter_metadata():
            if record.name == name:
                return dict(record.metadata)
    return {}


def iter_raw(bag: str | os.PathLike, topics: Sequence[str] | None = None) -> Iterator[tuple[Any, Any, Any]]:
    """(schema, channel, message) records in log-time order; ``message.data`` is the raw CDR."""
    from mcap.exceptions import McapError

    if truncation(bag) is not None:
        yield from _sequential_messages(bag, topics)
        return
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

    if truncation(bag) is not None:
        factory = DecoderFactory()
        for schema, channel, message in _sequential_messages(bag, topics):
            decode = factory.decoder_for(channel.message_encoding, schema)
            if decode is None:
                raise BagError(f"{bag}: no ros2msg/cdr decoder for topic {channel.topic}")
            yield channel.topic, message.log_time, decode(message.data)
        return
    with open(mcap_path(bag), "rb") as f:
        try:
            for _, channel, message, decoded in _reader(f, [DecoderFactory()]).iter_decoded_messages(
                topics=topics, log_time_order=True
            ):
                yield channel.topic, message.log_time, decoded
        except McapError as exc:
            raise BagError(f"{bag}: unreadable MCAP ({exc})") from None


def channels(bag: str | os.PathLike) -> list[dict]:
    """One dict per channel: topic, type (schema name), schema_encoding, message_encoding, metadata, count."""
    if truncation(bag) is not None:
        seq = read_sequential(bag)
        schemas, chans = seq.schemas, seq.channels
        counts = collections.Counter(m.channel_id for m in seq.messages)
    else:
        with open(mcap_path(bag), "rb") as f:
            summary = _reader(f).get_summary()
        if summary is None:
            raise BagError(f"{bag}: MCAP file has no summary (not closed properly)")
        schemas, chans = summary.schemas, summary.channels
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
    out = []
    for cid, ch in sorted(chans.items()):
        schema = schemas.get(ch.schema_id)
        out.append(
            {
                "topic": ch.topic,
                "type": schema.name if schema else "",
                "schema_encoding": schema.encoding if schema else "",
                "message_encoding": ch.message_encoding,
                "metadata": dict(ch.metadata),
                "count": counts.get(cid, 0),
            }
        )
    return out
