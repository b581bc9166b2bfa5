//! Integration tests of grdf live in `tests/`; this package has no code of its own.
