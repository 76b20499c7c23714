"""Opening ROS 1 bags (Debian's python3-rosbag) and reading several at once in time order.

A bag that rosbag cannot open as indexed (``.bag.active`` left by a killed ``rosbag record``, or a
file cut short) is reindexed in a temporary copy, so the user's file is never changed; what the
reindex recovers is read. Every problem is one line in ``notes``; nothing raises past open_bags
except BagImportError (no bag at all).
"""
from __future__ import annotations

import dataclasses
import heapq
import pathlib
import shutil
import struct
import tempfile
from typing import Dict, Iterator, List, Optional, Sequence, Tuple

from .errors import BagImportError

ACTIVE_SUFFIX = ".active"


def _rosbag():
    try:
        import rosbag  # Debian python3-rosbag (system python3)
    except ImportError as err:
        raise BagImportError("the ROS 1 bag library is missing: install python3-rosbag (apt) and run with "
                             "/usr/bin/python3") from err
    return rosbag


@dataclasses.dataclass
class OpenBag:
    path: pathlib.Path  # the user's file
    bag: object  # rosbag.Bag (of a reindexed temporary copy where needed)
    complete: bool  # opened as written (indexed); False: reindexed, possibly cut
    topics: Dict[str, str]  # topic -> message type
    start_ns: int
    end_ns: int
    messages_read: int = 0
    read_error: str = ""  # set when reading stopped early


def _reindexed_copy(path: pathlib.Path, work_dir: pathlib.Path, notes: List[str]):
    """rosbag reindex of a copy of `path`; the reindexed rosbag.Bag or None (noted)."""
    rosbag = _rosbag()
    why = ("unindexed (rosbag record did not close it)" if path.name.endswith(ACTIVE_SUFFIX)
           else "not indexed or cut short (truncated)")
    copy = work_dir / (path.name[:-len(ACTIVE_SUFFIX)] if path.name.endswith(ACTIVE_SUFFIX) else path.name)
    shutil.copyfile(path, copy)
    problem = ""
    try:
        fixing = rosbag.Bag(str(copy), "a", allow_unindexed=True)
    except (rosbag.ROSBagException, struct.error, OSError, ValueError) as err:
        notes.append(f"{path}: {why}, and not readable as a bag ({err}): skipped")
        return None
    try:
        for _ in fixing.reindex():
            pass
    except Exception as err:  # rosbag raises many types on a cut chunk; what was indexed stays
        problem = f" (reindex stopped: {type(err).__name__}: {err})"
    try:
        fixing.close()  # writes the index of what was reindexed
        bag = rosbag.Bag(str(copy))
    except Exception as err:
        notes.append(f"{path}: {why}; reindexing a copy failed ({type(err).__name__}: {err}): skipped")
        return None
    notes.append(f"{path}: {why}: reindexed a temporary copy, {bag.get_message_count()} messages recovered"
                 f"{problem}; the raw log is marked as cut")
    return bag


def open_bags(paths: Sequence[str], work_dir: pathlib.Path, notes: List[str]) -> List[OpenBag]:
    """Opens every bag (reindexing copies where needed); BagImportError when a path does not exist
    or no bag could be opened."""
    rosbag = _rosbag()
    if not paths:
        raise BagImportError("no bag given: bag_to_raw.py <bag>... --out DATA_ROOT")
    for name in paths:
        if not pathlib.Path(name).is_file():
            raise BagImportError(f"{name}: no such bag file")
    opened: List[OpenBag] = []
    for name in paths:
        path = pathlib.Path(name)
        complete = True
        try:
            bag = rosbag.Bag(str(path))
        except rosbag.ROSBagUnindexedException:
            bag, complete = _reindexed_copy(path, work_dir, notes), False
        except rosbag.ROSBagFormatException as err:
            if path.name.endswith(ACTIVE_SUFFIX):
                bag, complete = _reindexed_copy(path, work_dir, notes), False
            else:
                notes.append(f"{path}: not a ROS 1 bag ({err}): skipped")
                continue
        except (rosbag.ROSBagException, struct.error, ValueError) as err:
            bag, complete = _reindexed_copy(path, work_dir, notes), False
            if bag is None:
                notes.append(f"{path}: cannot be opened ({type(err).__name__}: {err})")
        if bag is None:
            continue
        info = bag.get_type_and_topic_info()
        topics = {topic: value.msg_type for topic, value in info.topics.items()}
        if bag.get_message_count() == 0:
            notes.append(f"{path}: holds no messages")
            start_ns = end_ns = 0
        else:
            start_ns, end_ns = int(bag.get_start_time() * 1e9), int(bag.get_end_time() * 1e9)
        opened.append(OpenBag(path=path, bag=bag, complete=complete, topics=topics, start_ns=start_ns, end_ns=end_ns))
    if not opened:
        raise BagImportError("none of the bags could be read: " + "; ".join(notes[-len(paths):]))
    return opened


def all_topics(bags: Sequence[OpenBag]) -> Dict[str, str]:
    topics: Dict[str, str] = {}
    for bag in bags:
        topics.update(bag.topics)
    return topics


class Undecodable:
    """A message whose bytes do not deserialize as its connection's type (passed on, then rejected)."""

    def __init__(self, datatype: str, error: Exception):
        self._type = datatype
        self.error = f"{type(error).__name__}: {error}"


def _messages(index: int, bag: OpenBag, topics: Sequence[str]) -> Iterator[Tuple[int, int, str, object]]:
    """(receive ns, bag index, topic, message) in the bag's time order; a read error ends the
    bag (kept in read_error) instead of the conversion. Messages are deserialized here, one by
    one, so that one bad message is one rejected sample, not the end of the bag."""
    wanted = [t for t in topics if t in bag.topics]
    if not wanted:
        return
    iterator = bag.bag.read_messages(topics=wanted, raw=True)
    while True:
        try:
            topic, (datatype, data, _, _, pytype), t = next(iterator)
        except StopIteration:
            return
        except Exception as err:  # a damaged chunk: rosbag and genpy raise many types
            bag.read_error = f"{type(err).__name__}: {err}"
            return
        bag.messages_read += 1
        try:
            message = pytype()
            message.deserialize(data)
        except Exception as err:  # genpy raises struct.error, DeserializationError, ValueError...
            message = Undecodable(datatype, err)
        yield t.to_nsec(), index, topic, message


def merged_messages(bags: Sequence[OpenBag], topics: Sequence[str]) -> Iterator[Tuple[int, str, object]]:
    """Every message of `topics` in every bag, merged in record-time order (split bags, bags of
    several machines): (receive ns, topic, message)."""
    streams = [_messages(index, bag, topics) for index, bag in enumerate(bags)]
    for receive_ns, _, topic, message in heapq.merge(*streams, key=lambda item: (item[0], item[1])):
        yield receive_ns, topic, message


def close_bags(bags: Sequence[OpenBag]) -> None:
    for bag in bags:
        try:
            bag.bag.close()
        except Exception:  # closing a read-only bag cannot lose data
            pass


def temporary_dir(parent: Optional[str] = None) -> tempfile.TemporaryDirectory:
    return tempfile.TemporaryDirectory(prefix="surgsync_bag_to_raw_", dir=parent)
