"""rosbag2 directories with MCAP storage, through rosbags (pure Python, no ROS install).

Reading streams: :func:`iter_messages` yields one message at a time in log-time order, so a
command over a bag of any length holds only what it keeps.  Damaged bags (missing, truncated,
corrupt files, unknown message types) become :class:`BagError` with one line naming the file.

Writing never loses data (README, "Outputs"):

* an existing output is refused unless ``overwrite`` is given, and then only a rosbag2 directory
  is replaced, never any other file or folder;
* the bag is built in a staging folder beside the output and moved into place only when complete:
  an interrupted or failed run leaves nothing, and only a complete output replaces an old one.
"""

from __future__ import annotations

import os
import shutil
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class BagError(Exception):
    """A bag cannot be read or written as asked (one line, names the file)."""


@dataclass(frozen=True, slots=True)
class RawMessage:
    """One message as stored: topic, type name, log time [ns] and CDR bytes."""

    topic: str
    msgtype: str
    stamp_ns: int
    data: bytes


def _one_line(path: Path, err: BaseException, what: str) -> BagError:
    return BagError(f'{path}: {what} ({type(err).__name__}: {err})'.splitlines()[0])


def bag_topics(path: str | Path) -> dict[str, str]:
    """Topic -> message type of a bag.

    Raises
    ------
    BagError
        Missing, truncated or corrupt bag.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag')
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
    if not path.exists():
        raise BagError(f'{path}: no such bag')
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
        sel = [c for c in conns if c.topic in wanted]
        it = reader.messages(connections=sel)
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


def bag_span(path: str | Path) -> tuple[int, int, int]:
    """Start and end [ns] and message count of a bag, from its metadata (no reading)."""
    path = Path(path)
    try:
        with Reader(path) as reader:
            return int(reader.start_time), int(reader.end_time), int(reader.message_count)
    except Exception as err:
        raise _one_line(path, err, 'cannot read bag') from None


class BagWriter:
    """Write serialised messages by topic; connections are added on first use."""

    def __init__(self, writer: Writer) -> None:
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
    return all(p.is_file() and (p.name == 'metadata.yaml' or p.suffix in ('.mcap', '.db3'))
               for p in path.iterdir())


def check_output(path: str | Path, *, overwrite: bool, inputs: Iterable[str | Path] = (),
                 kind: str = 'bag') -> Path:
    """The output path, checked against the rules of the module docstring.

    Raises
    ------
    BagError
        When the output is an input, exists without ``overwrite``, or is not a ``kind`` that
        may be replaced.
    """
    out = Path(path)
    for src in inputs:
        s = Path(src)
        if (s.exists() and out.exists() and os.path.samefile(s, out)) or (
                out.resolve() == s.resolve()):
            raise BagError(f'{out}: the output is an input; choose another output')
    if out.exists():
        if not overwrite:
            raise BagError(f'{out}: exists; give --overwrite to replace it')
        if kind == 'bag' and not is_bag_dir(out):
            raise BagError(f'{out}: exists and is not a bag; not replacing it')
        if kind == 'file' and not out.is_file():
            raise BagError(f'{out}: exists and is not a file; not replacing it')
    return out


@contextmanager
def staged(path: str | Path, *, overwrite: bool = False, inputs: Iterable[str | Path] = (),
           kind: str = 'file') -> Iterator[Path]:
    """A path to build the output at, which becomes ``path`` only when the block completes.

    ``kind`` is ``'file'`` or ``'bag'`` (a directory the block creates, named like the output so
    its storage files are too).  On any error, or an interrupt, what was built is removed and
    ``path`` is left as it was.
    """
    out = check_output(path, overwrite=overwrite, inputs=inputs, kind=kind)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = out.with_name(f'.{out.name}.partial-{os.getpid()}')
    stage.mkdir()
    try:
        built = stage / out.name
        yield built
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
        shutil.rmtree(stage, ignore_errors=True)


@contextmanager
def open_writer(path: str | Path, *, overwrite: bool = False,
                inputs: Iterable[str | Path] = ()) -> Iterator[BagWriter]:
    """A bag writer whose bag becomes ``path`` only when the block completes (module rules)."""
    with staged(path, overwrite=overwrite, inputs=inputs, kind='bag') as built, Writer(
            built, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        yield BagWriter(w)
