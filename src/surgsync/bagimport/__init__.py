"""ROS 1 bags -> offline raw log (docs/bag_import.md): rosrun surgsync bag_to_raw.py.

streams: the recorders' stream table (through the stream_table tool) fitted to the bags' topics;
bags: opening (reindexing unindexed or cut bags in a temporary copy) and time-ordered merging;
messages: message -> sample conversions; convert: the conversion; cli: the command line.
"""
from .convert import ImportOptions, ImportResult, convert_bags
from .errors import BagImportError

__all__ = ["BagImportError", "ImportOptions", "ImportResult", "convert_bags"]
