"""rosbag2 directories with MCAP storage, through rosbags (pure Python, no ROS install).

rosbags writes each bag's connections and ``metadata.yaml``; the MCAP file itself is written by
:class:`~.mcap_records.ChunkedStorage`, about six times faster per message than rosbags' own MCAP
storage and in the layout read fastest below.

Reading streams: :func:`iter_messages` yields one message at a time in log-time order, so a
command over a bag of any length holds only what it keeps.  Damaged bags (missing, truncated,
corrupt files, unknown message types) become :class:`BagError` with one line naming the file.

rosbags opens and checks every bag.  The messages of the layout this package and ``ros2 bag
record`` write by default -- one MCAP file, uncompressed chunks in time order -- are then read
chunk by chunk straight from the records (the MCAP specification's Chunk and Message records,
CRC checked), in the order rosbags gives: log time, then file order.  That is about three times
faster than rosbags' general reader; any other layout (compressed or overlapping chunks, split
files, no summary) goes through rosbags.

Writing never loses data (README, "Command line", the rules every command follows):

* an existing output is refused unless ``overwrite`` is given, and then only a rosbag2 directory
  is replaced, never any other file or folder;
* an output that is an input, lies inside an input folder (a bag's own files) or holds an input
  is refused, with or without ``overwrite``;
* the bag is built in a staging folder beside the output and moved into place only when complete:
  an interrupted or failed run leaves nothing, and only a complete output replaces an old one.
"""

from __future__ import annotations

import os
import shutil
import struct
import zlib
from contextlib import contextmanager, suppress
from itertools import pairwise
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, NamedTuple

from rosbags.rosbag2 import Reader, StoragePlugin
from rosbags.typesys import Stores, get_typestore

from vib_smoother_ros.bags.mcap_records import (
    CHUNK,
    CHUNK_INDEX,
    FOOTER_LEN,
    MAGIC,
    MESSAGE,
    OP_CHANNEL,
    OP_CHUNK,
    OP_CHUNK_INDEX,
    OP_FOOTER,
    OP_MESSAGE,
    OP_SCHEMA,
    RECORD,
    U16,
    U32,
    U64,
    BagFileWriter,
    read_string,
)
from vib_smoother_ros.types import NS_PER_S

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Iterator

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class BagError(Exception):
    """A bag cannot be read or written as asked (one line, names the file)."""


class RawMessage(NamedTuple):
    """One message as stored: topic, type name, log time [ns] and CDR bytes (a tuple: a long
    bag makes millions)."""

    topic: str
    msgtype: str
    stamp_ns: int
    data: bytes


def _one_line(path: Path, err: BaseException, what: str) -> BagError:
    """``what`` went wrong with the bag at ``path``, and the library's reason (or, when it gives
    none, as a MemoryError from a wild record length does, the kind of error)."""
    why = f'{type(err).__name__}: {err}' if str(err) else type(err).__name__
    return BagError(f'{path}: {what} ({why})'.splitlines()[0])


def _check_bag(path: Path) -> None:
    """Refuse, in words, what is no bag at all before a reader tries it (a folder without
    ``metadata.yaml`` read "Expected metadata file ... does not exist" naming the folder; an
    8-byte MCAP file, "TypeError: ord() expected a character")."""
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    if path.is_dir() and not (path / 'metadata.yaml').is_file():
        raise BagError(f'{path}: not a bag (a rosbag2 folder holds a metadata.yaml)')
    for f in storage_files(path):
        if f.suffix != '.mcap':
            continue
        with f.open('rb') as fh:
            head = fh.read(len(MAGIC))
        size = f.stat().st_size
        if head != MAGIC or size < 2 * len(MAGIC) + FOOTER_LEN:
            raise BagError(f'{f}: not an MCAP file, or truncated ({size} bytes'
                           f'{"" if head == MAGIC else ", no MCAP magic at the start"})')


def bag_topics(path: str | Path) -> dict[str, str]:
    """Topic -> message type of a bag.

    Raises
    ------
    BagError
        Missing, truncated or corrupt bag.
    """
    path = Path(path)
    _check_bag(path)
    try:
        with Reader(path) as reader:
            return {c.topic: c.msgtype for c in reader.connections}
    except Exception as err:  # rosbags raises many kinds for damaged files
        raise _one_line(path, err, 'cannot read bag') from None


def iter_messages(path: str | Path, topics: Iterable[str] | None = None
                  ) -> Iterator[RawMessage]:
    """The messages of a bag (optionally only ``topics``), one at a time in log-time order.

    Raises
    ------
    BagError
        Missing, truncated or corrupt bag, or a requested topic that is not in it; a bag that is
        damaged part-way raises when the reading gets there.
    """
    path = Path(path)
    _check_bag(path)
    try:
        reader = Reader(path)
        reader.open()
    except Exception as err:
        raise _one_line(path, err, 'cannot read bag') from None
    try:
        conns = list(reader.connections)
        present = {c.topic for c in conns}
        wanted = set(topics) if topics is not None else present
        missing = sorted(wanted - present)
        if missing:
            raise BagError(f'{path}: missing topic(s) {", ".join(missing)} '
                           f'(has: {", ".join(sorted(present)) or "none"})')
        fast = _chunked(path, wanted)
        if fast is not None:
            yield from fast
            return
        it = reader.messages(connections=[c for c in conns if c.topic in wanted])
        while True:
            try:
                c, t, raw = next(it)
            except StopIteration:
                return
            except Exception as err:
                raise _one_line(path, err, 'damaged bag') from None
            yield RawMessage(c.topic, c.msgtype, t, bytes(raw))
    finally:
        with suppress(Exception):  # a damaged bag may fail to close; the error above says why
            reader.close()


STORAGE_SUFFIXES: Final = ('.mcap', '.db3')
"""The storage files of a rosbag2 folder (MCAP, SQLite)."""


def storage_files(path: Path) -> list[Path]:
    """A bag's storage files: those in a rosbag2 folder, or the bare file itself (rosbags also
    opens a bare .mcap file)."""
    return [p for p in path.iterdir() if p.suffix in STORAGE_SUFFIXES] if path.is_dir() else [path]


def _chunked(path: Path, topics: set[str]) -> Iterator[RawMessage] | None:
    """The messages on ``topics`` read straight from the chunks (module docstring), or None
    when the bag is not one MCAP file of uncompressed, time-ordered, indexed chunks."""
    files = storage_files(path)
    if len(files) != 1 or files[0].suffix != '.mcap':
        return None
    try:
        with files[0].open('rb') as fh:
            layout = _summary(fh, files[0].stat().st_size)
    except _SummaryCrcError as err:
        raise BagError(f'{files[0]}: damaged bag ({err}; `mcap recover` may rebuild it)'
                       ) from None
    except (OSError, ValueError, struct.error):
        return None  # rosbags opened it: let it read it
    if layout is None:
        return None
    channels, chunks = layout
    wanted = {cid: c for cid, c in channels.items() if c[0] in topics}
    return _chunk_messages(path, files[0], wanted, chunks)


class _SummaryCrcError(ValueError):
    """The summary section fails its CRC: its chunk index cannot be trusted to name every
    chunk."""


def _summary(fh: Any, size: int) -> tuple[dict[int, tuple[str, str]], list[tuple[int, int]]
                                          ] | None:
    """Channels (id -> topic, type) and chunks (offset, length) from the summary section, or
    None when the chunks are compressed or overlap in time.

    Raises
    ------
    _SummaryCrcError
        When the footer's summary CRC (non-zero) does not match the summary section and the
        footer's fields before it (a damaged index could leave chunks out unseen).
    """
    fh.seek(size - FOOTER_LEN)
    tail = fh.read(FOOTER_LEN)
    if tail[-8:] != MAGIC or tail[0] != OP_FOOTER:
        return None
    start = U64.unpack_from(tail, 9)[0]
    if start == 0:
        return None
    fh.seek(start)
    buf = fh.read(size - FOOTER_LEN - start)
    crc = U32.unpack_from(tail, 25)[0]  # after the opcode, length and two offsets
    if crc and zlib.crc32(tail[:25], zlib.crc32(buf)) != crc:
        raise _SummaryCrcError('its summary section fails its CRC')
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, int]] = {}
    index: list[tuple[int, int, int, int]] = []
    at = 0
    while at < len(buf):
        op, n = RECORD.unpack_from(buf, at)
        at += 9
        if op == OP_SCHEMA:
            schemas[U16.unpack_from(buf, at)[0]] = read_string(buf, at + 2)[0]
        elif op == OP_CHANNEL:
            cid, sid = U16.unpack_from(buf, at)[0], U16.unpack_from(buf, at + 2)[0]
            channels[cid] = (read_string(buf, at + 4)[0], sid)
        elif op == OP_CHUNK_INDEX:
            t0, t1, offset, length = CHUNK_INDEX.unpack_from(buf, at)
            j = at + 32
            j += 4 + U32.unpack_from(buf, j)[0] + 8  # message index offsets and length
            if read_string(buf, j)[0]:
                return None  # compressed
            index.append((offset, length, t0, t1))
        at += n
    index.sort()
    if not index or any(b[2] < a[3] for a, b in pairwise(index)):
        return None  # overlapping chunks: rosbags merges them
    return ({cid: (topic, schemas.get(sid, '')) for cid, (topic, sid) in channels.items()},
            [(offset, length) for offset, length, _, _ in index])


def _chunk_messages(path: Path, mcap: Path, channels: dict[int, tuple[str, str]],
                    chunks: list[tuple[int, int]]) -> Iterator[RawMessage]:
    """Each chunk's messages on ``channels``, sorted by log time (stable: file order)."""
    with mcap.open('rb') as fh:
        for offset, length in chunks:
            try:
                fh.seek(offset)
                rec = fh.read(9 + length)
                _, _, size, crc = CHUNK.unpack_from(rec, 9)
                at = 9 + 28
                at += 4 + U32.unpack_from(rec, at)[0]  # the (empty) compression name
                n = U64.unpack_from(rec, at)[0]
                at += 8  # the chunk's records are rec[at:stop]
                stop = at + n
                if rec[0] != OP_CHUNK or len(rec) < stop or n != size or (
                        crc and zlib.crc32(memoryview(rec)[at:stop]) != crc):
                    raise ValueError(f'chunk at byte {offset} is damaged')
                msgs = []
                while at < stop:
                    op, m = RECORD.unpack_from(rec, at)
                    end = at + 9 + m
                    if end > stop:
                        raise ValueError(f'a record runs past its chunk at byte {offset}')
                    if op == OP_MESSAGE:
                        cid, _, t, _ = MESSAGE.unpack_from(rec, at + 9)
                        c = channels.get(cid)
                        if c is not None:
                            msgs.append(RawMessage(c[0], c[1], t, rec[at + 31:end]))
                    at = end
            except (ValueError, IndexError, struct.error) as err:
                raise _one_line(path, err, 'damaged bag') from None
            msgs.sort(key=lambda r: r.stamp_ns)
            yield from msgs


def within_gap(bag: str | Path, msgs: Iterator[RawMessage], max_gap_s: float,
               last: list[int] | None = None) -> Iterator[RawMessage]:
    """The messages, refusing a jump in time larger than ``max_gap_s`` (a wild stamp) from
    ``last[0]`` on (replay: the bag's declared start; None: the first of ``msgs``, for a reader
    of a few topics, whose time starts there); ``last[0]`` then follows the latest stamp read
    (the end the messages, not the metadata, give)."""
    for m in msgs:
        if last is None:
            last = [m.stamp_ns]
        if m.stamp_ns - last[0] > max_gap_s * NS_PER_S:
            raise BagError(f'{bag}: a gap of {(m.stamp_ns - last[0]) / NS_PER_S:.6g} s before '
                           f'the {m.topic} message at {m.stamp_ns} ns; give --max-gap to allow '
                           'it')
        last[0] = max(last[0], m.stamp_ns)
        yield m


def bag_span(path: str | Path) -> tuple[int, int, int]:
    """Start and end [ns] and message count of a bag, from its metadata (no reading)."""
    path = Path(path)
    _check_bag(path)
    try:
        with Reader(path) as reader:
            return int(reader.start_time), int(reader.end_time), int(reader.message_count)
    except Exception as err:
        raise _one_line(path, err, 'cannot read bag') from None


class BagWriter:
    """Write serialised messages by topic; connections are added on first use."""

    def __init__(self, writer: BagFileWriter) -> None:
        self._writer = writer
        self._conns: dict[str, Any] = {}
        self.count = 0

    def set_metadata(self, key: str, value: str) -> None:
        """Store a custom metadata entry (rosbag2 ``custom_data``)."""
        self._writer.set_custom_data(key, value)

    def write(self, topic: str, msgtype: str, stamp_ns: int, data: bytes) -> None:
        """Write one message's CDR bytes (:mod:`vib_smoother_ros.codec`)."""
        conn = self._conns.get(topic)
        if conn is None:
            conn = self._writer.add_connection(topic, msgtype, typestore=TYPESTORE)
            self._conns[topic] = conn
        self._writer.write(conn, stamp_ns, data)
        self.count += 1


def is_bag_dir(path: Path) -> bool:
    """True for a rosbag2 directory (a metadata.yaml and storage files, nothing else inside)."""
    if not path.is_dir() or not (path / 'metadata.yaml').is_file():
        return False
    return all(p.is_file() and (p.name == 'metadata.yaml' or p.suffix in STORAGE_SUFFIXES)
               for p in path.iterdir())


def check_output(path: str | Path, *, overwrite: bool, inputs: Iterable[str | Path] = (),
                 kind: str | Callable[[Path], bool] = 'bag') -> Path:
    """The output path, checked against the rules of the module docstring.

    ``kind`` is ``'bag'``, ``'file'`` or a test of what an existing output must be for
    ``--overwrite`` to replace it (a sweep's folder of results).

    Raises
    ------
    BagError
        When the output is, is inside or holds an input, exists without ``overwrite``, or is not
        a ``kind`` that may be replaced.
    """
    out = Path(path)
    for src in inputs:
        s = Path(src)
        if (s.exists() and out.exists() and os.path.samefile(s, out)) or (
                out.resolve() == s.resolve()):
            raise BagError(f'{out}: the output is an input; choose another output')
        if s.is_dir() and out.resolve().is_relative_to(s.resolve()):
            raise BagError(f'{out}: the output is inside the input {s}; choose another output')
        if s.resolve().is_relative_to(out.resolve()):
            raise BagError(f'{out}: the output holds the input {s}; choose another output')
    if out.exists():
        if not overwrite:
            raise BagError(f'{out}: exists; give --overwrite to replace it')
        if kind == 'bag' and not is_bag_dir(out):
            raise BagError(f'{out}: exists and is not a bag; not replacing it')
        if kind == 'file' and not out.is_file():
            raise BagError(f'{out}: exists and is not a file; not replacing it')
        if callable(kind) and not kind(out):
            raise BagError(f'{out}: exists and is not an output of this command; not '
                           'replacing it')
    return out


@contextmanager
def staged(path: str | Path, *, overwrite: bool = False, inputs: Iterable[str | Path] = (),
           kind: str | Callable[[Path], bool] = 'file') -> Iterator[Path]:
    """A path to build the output at, which becomes ``path`` only when the block completes.

    ``kind`` is ``'file'``, ``'bag'`` (a directory the block creates, named like the output so
    its storage files are too) or a test of a directory that may be replaced
    (:func:`check_output`).  On any error, or an interrupt, what was built is removed and
    ``path`` is left as it was.  The staging folder is only ever one this call created; should
    the old output fail to move back into place, the folder is kept, since it then holds it.
    What stands at ``path`` when the block completes is checked again (it may have appeared
    during the work), so only what the rules allow is ever replaced.  Missing parent folders
    are made (as ``ros2 bag record -o`` does) and, when no output comes, removed again if still
    empty.
    """
    out = check_output(path, overwrite=overwrite, inputs=inputs, kind=kind)
    out = out.parent.resolve() / out.name  # a/../b: no folder a, and b is not taken for new
    made = [p for p in out.parents if not p.exists()]  # innermost first
    stage = out.with_name(f'.{out.name}.partial-{os.getpid()}')
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        stage.mkdir()
    except OSError as err:  # named so, not as the hidden staging folder the user never gave
        _remove_if_empty(made)
        raise BagError(f'{out}: cannot write in {out.parent} ({err.strerror or err})') from None
    try:
        built = stage / out.name
        yield built
        check_output(path, overwrite=overwrite, inputs=inputs, kind=kind)
        if out.exists():  # only a complete output replaces the old one
            old = stage / '.old'
            out.rename(old)
            try:
                built.rename(out)
            except BaseException:
                old.rename(out)  # the new output cannot take its place: the old one stays
                raise
        else:
            built.rename(out)
    finally:
        stranded = (stage / '.old').exists() and not out.exists()  # the old output, unrestored
        if not stranded:
            shutil.rmtree(stage, ignore_errors=True)
        if not out.exists():
            _remove_if_empty(made)


def _remove_if_empty(folders: Iterable[Path]) -> None:
    """Remove the folders (innermost first) that are still empty; a full one is someone else's
    by now, and kept."""
    for folder in folders:
        with suppress(OSError):
            folder.rmdir()


@contextmanager
def open_writer(path: str | Path, *, overwrite: bool = False,
                inputs: Iterable[str | Path] = ()) -> Iterator[BagWriter]:
    """A bag writer whose bag becomes ``path`` only when the block completes (module rules)."""
    with staged(path, overwrite=overwrite, inputs=inputs, kind='bag') as built, BagFileWriter(
            built, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        yield BagWriter(w)
