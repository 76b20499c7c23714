"""Live synchronized packets (the online recorder's ~synced topic, surgsync/SyncedFrame)."""
from .echo_stats import EchoStats, StreamOffsets  # noqa: F401
