//! Shared helpers for lingo's integration tests (the tests themselves live in tests/tests/).
