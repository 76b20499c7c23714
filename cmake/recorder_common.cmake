# recorder_common targets and tests (see docs/architecture.md)
