//! Workspace integration and snapshot tests of vpt live in `tests/tests/`; this library is empty.
