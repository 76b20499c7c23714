# online_recorder targets and tests (see docs/architecture.md)
