//! Cross-crate integration tests live in `tests/tests/`, one file per paper figure or table.
