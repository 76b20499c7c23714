"""The offline raw log (docs/raw_log_format.md): ``reader`` (kinematic logs and timetables),
``recording`` (a raw log folder opened and checked as a whole), ``writer`` (writes the format, used
by the bag importer and the test factories)."""
