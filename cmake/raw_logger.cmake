# raw_logger targets and tests (see docs/architecture.md)
