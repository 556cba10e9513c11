"""Fake model APIs on 127.0.0.1 speaking each provider's real wire format, for contract tests."""
