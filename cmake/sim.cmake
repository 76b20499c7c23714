# sim targets and tests (see docs/architecture.md)
